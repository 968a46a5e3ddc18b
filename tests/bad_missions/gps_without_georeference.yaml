mission: gps
field: paper-65
start: { lane: 3, y_m: 10.0, heading: up }
samples:
  - { lat: 42.02031, lon: -93.77412, label: gps-7 }
