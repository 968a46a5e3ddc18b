# Values typed in other units: 12-inch rows as 12, rows of 7,000 ft as 7000. Each is a
# warning (an orchard may be 8 m apart), not an error.
name: feet
rows: 12
row_spacing_m: 12.0
row_length_m: 7000.0
