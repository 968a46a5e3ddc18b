# A small field beside the farmyard: 12 rows of 30-inch (0.76 m) corn, 40 m long, 8 m
# headlands, a trailer parked on the bottom headland and a power pole on the top one. The
# lane graph's row switch cannot pass the trailer; `hybrid-astar` plans around it.
name: yard-12
rows: 12
row_spacing_m: 0.76
row_length_m: 40.0
headland_m: 8.0
obstacles:
  - { name: trailer, x_m: [3.6, 5.9], y_m: [-4.5, -1.2] }
  - name: power pole
    polygon: [[-1.3, 41.0], [-1.0, 41.0], [-1.0, 41.3], [-1.3, 41.3]]
