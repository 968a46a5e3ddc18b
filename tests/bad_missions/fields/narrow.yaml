# A test field: lanes 2 and 3 both blocked from 40 to 60 m, so row 3 cannot be sampled there.
name: narrow
rows: 5
row_spacing_m: 1.0
row_length_m: 100.0
outer_lanes: false
blocked:
  - { lane: 2, from_y_m: 40.0, to_y_m: 60.0 }
  - { lane: 3, from_y_m: 40.0, to_y_m: 60.0 }
