# Command validation rules for hardware-in-the-loop runs and for
# `selene validate` (io/include/selene/io/command_validation.h).
validation:
  cmd_period_s: 0.02          # CMD_VEL at 50 Hz (GenMsgCycleTime 20 in selene.dbc)
  period_jitter_s: 0.005
  max_accel_m_s2: 1.0         # [assumed] how fast a command may change the speed
  max_jerk_m_s3: 10.0
  max_yaw_accel_rad_s2: 2.0
  heartbeat_timeout_s: 0.3    # three missed 100 ms heartbeats
  max_age_s: 0.1
  max_future_s: 0.005
  require_armed: true
