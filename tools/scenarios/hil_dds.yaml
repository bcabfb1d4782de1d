# Hardware in the loop over DDS: the multibody LER on the default scenario's
# terrain, driven by whatever publishes geometry_msgs/msg/Twist on /cmd_vel
# (ROS 2: `ros2 topic pub`, teleop_twist_keyboard, a flight controller on
# Cyclone DDS or Fast DDS; no ROS install is needed on this side). Every
# command is checked against the CAN rules' timing and rate limits
# (io/can/rules.yaml) and recorded with the telemetry to OUT/dds.mcap, which
# `selene validate` and `selene replay` read. Paths are relative to this file.
#   build/selene run tools/scenarios/hil_dds.yaml --out runs/hil
name: hil_dds
description: the LER over DDS on the default site, commands validated and recorded
site: {lat_deg: -70.0, lon_deg: 20.0}
time: {step_s: 0.01, duration_s: 600, epoch_utc: "2027-01-25T00:00:00Z"}
loop: {mode: realtime}
terrain:   # the default scenario's site (the same generated cache)
  synthetic: {enabled: true, seed: 1, size: 1024, spacing_m: 0.25, crater_max_diameter_m: 40,
              rock_max_height_m: 0.8}
rover:
  model: multibody
  command: external
  vehicle_file: ../../vehicle/models/ler.yaml
comms: {enabled: true, base_x_m: 36, base_y_m: 10}
io:
  dds:
    enabled: true
    domain_id: 0
    record: true
    rules_file: ../../io/can/rules.yaml
    watchdog_ms: 500
render: {window_m: 256}   # as the default scenario: the terrain drawn at its own detail
