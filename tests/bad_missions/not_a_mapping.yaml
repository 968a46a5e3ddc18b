- row: 12
  y_m: 45.0
