# A budget of nothing, and a second budget.
mission: budget
field: demo-8
start: { lane: 1, y_m: 0.0, heading: up }
max_duration_s: 0
max_length_m: 500
samples:
  - { row: 3, y_m: 12.0 }
