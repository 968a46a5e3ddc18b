# A small field to try furrow on: 8 rows of 30-inch (0.76 m) corn, 30 m long, one cross-alley.
name: demo-8
rows: 8
row_spacing_m: 0.76
row_length_m: 30.0
alleys:
  - { y_m: 15.0, width_m: 3.0 }
blocked:
  - { lane: 3, from_y_m: 20.0, to_y_m: 25.0 }
