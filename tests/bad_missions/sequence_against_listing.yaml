# `order as listed` visits the samples as listed: a sequence or a `first` sequence that says
# otherwise is an error.
mission: bags
field: demo-8
order: as-listed
start: { lane: 1, y_m: 0.0, heading: up }
samples:
  - { row: 3, y_m: 12.0, label: plot-1 }
  - { row: 6, y_m: 27.5, label: plot-2 }
  - { row: 4, y_m: 5.0, label: plot-3 }
sequences:
  - [plot-2, plot-1]
  - first: [plot-3]
