# The sample-failure policy out of range: too many retries, and no such choice after them.
mission: failing
field: demo-8
start: { lane: 1, y_m: 0.0, heading: up }
on_sample_failure: { retry: 11, then: continue, tries: 2 }
samples:
  - { row: 3, y_m: 12.0 }
