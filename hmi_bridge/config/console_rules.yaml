# Validation rules for the operator's commands in `selene drive`
# (io/include/selene/io/command_validation.h): what goes up the link at
# 10 Hz, checked as it is sent; every violation is published on /validation.
validation:
  cmd_period_s: 0.1           # the uplink's command rate
  period_jitter_s: 0.05
  max_accel_m_s2: 1.0         # [assumed] as io/can/rules.yaml
  max_jerk_m_s3: 10.0
  max_yaw_accel_rad_s2: 2.0
  heartbeat_timeout_s: 0.3
  max_age_s: 0.5
  max_future_s: 0.005
  require_armed: false
