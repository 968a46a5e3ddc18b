# One point 20 cm off its row (snapped, a warning), one between two rows (an error), and a
# start heading across the rows.
mission: gps
field: iowa-corn
start: { lat: 42.02029959, lon: -93.77396788, heading_deg: 91.5 }
samples:
  - { lat: 42.02119588, lon: -93.77361895, label: off-by-20-cm }
  - { lat: 42.02119588, lon: -93.77361680, label: between-rows }
  - { lat: 95.0, lon: -93.77, label: not-on-earth }
