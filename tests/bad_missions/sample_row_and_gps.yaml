# A sample given both as a row and as a GPS point.
mission: two-ways
field: iowa-corn
start: { lane: 4, y_m: 0.0, heading: up }
samples:
  - { row: 3, lat: 42.0203, lon: -93.7740 }
  - { lat: 42.0203 }
