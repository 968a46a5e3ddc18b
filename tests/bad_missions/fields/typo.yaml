# A typo (row_spacng_m) and a key furrow does not know.
name: typo
rows: 6
row_spacng_m: 0.76
row_length_m: 100.0
colour: green
