mission: rows
field: paper-65
start: { lane: 3, y_m: 10.0, heading: up }
samples:
  - { row: 66, y_m: 45.0 }
  - { row: 0, y_m: 45.0 }
