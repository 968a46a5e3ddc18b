# The robot file of `furrow amiga-sim`: a simulated Amiga on this machine, farm-ng's canbus
# and filter services over furrow's vehicle model, to rehearse
# `furrow run MISSION --vehicle robots/amiga-sim.yaml` without a robot. Start
# `furrow amiga-sim MISSION` first (in another tmux pane): it serves on these ports.
name: amiga-sim
amiga:
  host: 127.0.0.1
  canbus_port: 6001    # furrow amiga-sim --canbus-port
  filter_port: 20001   # furrow amiga-sim --filter-port
localisation:
  max_sigma_m: 0.05
  max_estimate_age_s: 0.3
