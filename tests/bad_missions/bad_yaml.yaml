mission: broken
field: paper-65
samples: [ { row: 12, y_m: 45.0 }
