# Sampling points from the agronomist's GPS survey; furrow snaps each to its row.
mission: gps-survey
field: iowa-corn
planner: astar
start: { lat: 42.02029959, lon: -93.77396788, heading_deg: 1.5 }
order: nearest
on_unreachable: skip
finish: start
samples:
  - { lat: 42.02070572, lon: -93.77388933, label: gps-1 }
  - { lat: 42.02137719, lon: -93.77370961, label: gps-2 }
  - { lat: 42.02040571, lon: -93.77381396, label: gps-3 }
