# A GPS sample 1.1 km north of the field, and one beside it (beyond row 1).
mission: far
field: iowa-corn
start: { lane: 4, y_m: 0.0, heading: up }
samples:
  - { lat: 42.0302, lon: -93.7740 }
  - { lat: 42.0210, lon: -93.7750 }
