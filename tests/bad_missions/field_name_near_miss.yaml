# A field name one letter off a shipped one.
mission: near-miss
field: yard-13
start: { lane: 1, y_m: 0.0, heading: up }
samples:
  - { row: 3, y_m: 12.0 }
