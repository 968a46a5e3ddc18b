# Rows in a geographic CRS: the origin is longitude and latitude in degrees.
name: geographic
rows: 6
row_spacing_m: 0.76
row_length_m: 100.0
crs: EPSG:4326
origin: { easting_m: -93.774, northing_m: 42.0203 }
row_azimuth_deg: 0.0
