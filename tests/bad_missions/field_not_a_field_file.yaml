# A field that is not a field file: its content is never quoted.
mission: not-a-field
field: ../../Cargo.toml
start: { lane: 1, y_m: 0.0, heading: up }
samples:
  - { row: 3, y_m: 12.0 }
