# Whole numbers past what furrow counts in (i64): each error quotes the number as written,
# never 9223372036854775807, and none of them is "not a whole number".
mission: big
field: demo-8
start: { lane: 1, y_m: 0, heading: up }
order: fastest
on_sample_failure: { retry: 99999999999999999999, then: skip }
tour: { seed: 18446744073709551615 }
max_duration_s: 1e308
samples:
  - { row: -99999999999999999999, y_m: 3 }
