# A test field: lane 2 is blocked below and above the alley, so from lane 2 at 45 m only
# the alley leads out (astar finds it; the heuristic, which uses row ends only, cannot).
name: boxed
rows: 5
row_spacing_m: 1.0
row_length_m: 100.0
outer_lanes: false
alleys:
  - { y_m: 50.0, width_m: 2.0 }
blocked:
  - { lane: 2, from_y_m: 20.0, to_y_m: 30.0 }
  - { lane: 2, from_y_m: 70.0, to_y_m: 80.0 }
