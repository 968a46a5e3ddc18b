# A 30-inch (0.76 m) corn field with two cross-alleys and two flagged stretches.
name: iowa-corn
rows: 48
row_spacing_m: 0.76
row_length_m: 180.0
outer_lanes: true
alleys:
  - { y_m: 60.0, width_m: 3.0 }
  - { y_m: 120.0, width_m: 3.0 }
blocked:
  - { lane: 12, from_y_m: 50.0, to_y_m: 55.0 }   # washout
  - { lane: 30, from_y_m: 140.0, to_y_m: 150.0 } # flagged plot
# Row 1's bottom end in UTM zone 15N (42.0203 N, 93.7740 W); the rows run 1.5 deg east of
# grid north.
crs: EPSG:32615
origin: { easting_m: 435919.332, northing_m: 4652319.856 }
row_azimuth_deg: 1.5
