mission: backwards
field: paper-65
start: { lane: 3, y_m: 10.0, heading: up }
samples:
  - { rows: "44..40", y_m: 100.0 }
  - { rows: "forty", y_m: 100.0 }
