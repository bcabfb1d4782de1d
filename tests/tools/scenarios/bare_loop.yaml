# The bare real-time loop (the default scenario before it had a site): no
# rover, terrain or power, for the tests of the loop, its timing and its report.
# Every key not written here takes its default; `selene scenario schema`
# lists them all with units and ranges.
name: bare_loop
description: >
  Real-time loop at 100 Hz for two minutes, starting at the epoch below.
time:
  epoch_utc: 2026-01-01T00:00:00Z
  step_s: 0.01
  duration_s: 120
loop:
  mode: realtime
  spin_us: 150
log:
  status_period_s: 5
