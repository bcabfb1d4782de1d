# Lockstep co-simulation over DDS (seed 001: the dynamics coupled to a
# Simulink controller called at every integration step): the multibody LER on
# the default scenario's terrain, advanced one 10 ms tick at a time, each tick
# as soon as the controller has answered it. The controller reads
# nav_msgs/msg/Odometry on /odom and answers each with a
# geometry_msgs/msg/TwistStamped on /cmd_vel carrying the odometry's stamp
# (docs/hil.md, "Lockstep co-simulation"). The same controller gives the same
# telemetry, bit for bit, on every run. Paths are relative to this file.
#   build/selene run tools/scenarios/lockstep_dds.yaml --out runs/lockstep
name: lockstep_dds
description: the LER in lockstep with a controller over DDS, on the default site
site: {lat_deg: -70.0, lon_deg: 20.0}
time: {step_s: 0.01, duration_s: 60, epoch_utc: "2027-01-25T00:00:00Z"}
terrain:   # the default scenario's site (the same generated cache)
  synthetic: {enabled: true, seed: 1, size: 1024, spacing_m: 0.25, crater_max_diameter_m: 40,
              rock_max_height_m: 0.8}
rover:
  model: multibody
  command: external
  vehicle_file: ../../vehicle/models/ler.yaml
io:
  telemetry_log_hz: 100   # OUT/telemetry.csv: every tick's state, exact to the bit
  dds:
    enabled: true
    domain_id: 0
    lockstep: true
    lockstep_timeout_s: 5    # a tick waits this long for its command
    lockstep_connect_s: 60   # the start waits this long for the controller
    record: true
