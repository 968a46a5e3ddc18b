# Every value wrong in its own way.
name: bad-values
rows: 6
row_spacing_m: 1e308
row_length_m: -100.0
headland_m: 0
crs: EPSG:99999999
origin: { easting_m: 435919.3, northing_m: 4652319.9 }
row_azimuth_deg: 0.0
