# A second YAML document after the mission, which would be ignored.
mission: first
field: demo-8
start: { lane: 1, y_m: 0.0, heading: up }
samples:
  - { row: 3, y_m: 12.0 }
---
mission: second
field: paper-65
