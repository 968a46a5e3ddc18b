# Numbers no Amiga-class robot has: each is an error with its range and why.
mission: robot-ranges
field: demo-8
robot: { track_m: 1e12, length_m: 1e12, speed_mps: 1e-300, yaw_rate_dps: 0.0 }
start: { lane: 1, y_m: 0.0, heading: up }
samples:
  - { row: 3, y_m: 12.0 }
