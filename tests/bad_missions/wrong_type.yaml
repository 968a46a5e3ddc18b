mission: types
field: paper-65
robot: { speed_mps: fast, turn_s: 0 }
start: { lane: 3.5, y_m: 10.0, heading: up }
samples:
  - { row: twelve, y_m: 45.0 }
  - { row: 12 }
  - plot-7
