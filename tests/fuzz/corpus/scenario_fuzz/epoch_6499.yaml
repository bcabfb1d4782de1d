# Selene's built-in default scenario: what `tools/start` runs.
# Every key not written here takes its default; `selene scenario schema`
# lists them all with units and ranges.
name: default
description: >
  Real-time loop at 100 Hz for two minutes, starting at the epoch below.
time:
  epoch_utc: 6499-01-01T00:00:00Z
  step_s: 0.01
  duration_s: 120
loop:
  mode: realtime
  spin_us: 150
log:
  status_period_s: ‘
