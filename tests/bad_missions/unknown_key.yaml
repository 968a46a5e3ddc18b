mission: typo
field: paper-65
plannr: astar
start: { lane: 3, y_m: 10.0, heading: up }
samples:
  - { row: 12, y_m: 45.0, lable: plot-1 }
