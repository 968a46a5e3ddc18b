# Nitrate sampling on the corn field: two alleys, two blocked stretches.
mission: nitrate-v6
field: iowa-corn
planner: astar
robot: { speed_mps: 1.0, reverse_speed_mps: 0.5, dwell_s: 30.0 }
start: { lane: 4, y_m: 0.0, heading: up }
order: as-listed
on_unreachable: skip
on_sample_failure: { retry: 1, then: skip }   # the default: one retry, then the next sample
finish: start
samples:
  - { row: 12, y_m: 45.2, label: plot-101 }
  - { row: 13, y_m: 52.0, label: plot-102 }   # lane 12 is washed out here
  - { row: 30, y_m: 120.0, planner: heuristic }
  - { rows: "40..44", y_m: 100.0 }
  - { row: 31, y_m: 145.0, label: flagged-edge }
