# `samples: null`: no list of samples.
mission: null-samples
field: demo-8
start: { lane: 1, y_m: 0.0, heading: up }
samples: null
