# The paper's experiment field ("Evaluating Path Planning Strategies for Efficient Nitrate
# Sampling in Crop Rows"): 65 rows, 207 m corridors, lanes only between rows.
name: paper-65
rows: 65
row_spacing_m: 2.38
row_length_m: 207.0
outer_lanes: false
