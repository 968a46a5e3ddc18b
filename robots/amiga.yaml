# The robot file of a farm-ng Amiga, for `furrow run MISSION --vehicle robots/amiga.yaml`.
# It names the machine, not the mission: the same mission runs on the simulator (no
# --vehicle) and on this robot. Copy it per robot (robots/amiga-north.yaml, ...).
name: amiga
amiga:
  # furrow runs on the Amiga's brain (over SSH): its services listen on the brain itself.
  host: localhost
  canbus_port: 6001    # the canbus service: velocity commands (/twist)
  filter_port: 20001   # the filter service: the pose estimate (/state)
# No motion unless the filter has converged, its position sigma is at most max_sigma_m and
# its estimate is at most max_estimate_age_s old (these are the defaults).
localisation:
  max_sigma_m: 0.05
  max_estimate_age_s: 0.3
# The arm: a program run at each sample with the robot at rest, given the sample as
# arguments ({index} {label} {row} {y_m} {x_m} {yaw_deg}) and as FURROW_SAMPLE_* variables;
# exit status 0 is sampled. A relative path is taken from this file's directory. Without a
# `sample` section the robot stands for the mission's dwell. No placeholder may stand inside
# an `sh -c` script (it would run as code): there, read $FURROW_SAMPLE_LABEL and the others.
# sample:
#   command: [arm/sample-stalk, --row, "{row}", --y, "{y_m}", --label, "{label}"]
#   timeout_s: 60
# The GPS, for a geo-referenced field (crs, origin, row_azimuth_deg in the field file): its
# fixes put the robot in the field (it must stand within max_start_offset_m of the mission's
# start) and correct the heading the placement gave as it drives. Measure the antenna's
# place on the robot (forward and left of its centre, as for farm-ng's Filter app). Without
# a `gps` section every field is tied to the robot where it stands (the start pose).
# gps:
#   port: 50010
#   antenna: { forward_m: 0.0, left_m: 0.0 }
#   max_sigma_m: 0.03
#   max_start_offset_m: 0.3
# The robot's own timing, as `furrow calibrate JOURNAL... --write robots/amiga.yaml` fits it
# from this robot's journals (the section is replaced or appended; the rest of this file is
# kept as written). A run with --vehicle on this file plans, estimates and drives with these
# instead of the mission's settings, and says so for each one it replaces. Any of the keys
# speed_mps, reverse_speed_mps, accel_mps2, yaw_rate_dps, dwell_s; without the section the
# mission's settings are used.
# timing:
#   speed_mps: 0.93
#   accel_mps2: 0.42
