# A kinematic traverse near the lunar south pole (Shackleton rim latitude)
# with the power assembly and line of sight to a base at the start point.
# Flat ground: give terrain.cache (selene terrain import / synth) for the
# terrain horizon and a real line of sight.
name: south_pole_power
description: 800 m loop with a 10 min science stop, LER-like power figures, 2021-03-21 start as in LSOS
time:
  epoch_utc: 2021-03-21T18:08:00Z
  step_s: 0.1
  duration_s: 7200
loop:
  mode: batch
site:
  lat_deg: -89.45
  lon_deg: 222.0
traverse:
  waypoints_file: south_pole_traverse.csv
  speed_m_s: 1.0
  capture_radius_m: 3.0
power:
  enabled: true
  panel:
    max_power_w: 2000
    sun_tracking: false
  battery:
    capacity_kWh: 20
    initial_soc: 0.8
  consumer:
    mass_kg: 3000
    rolling_resistance_fraction: 0.05
    hotel_load_w: 300
  # the same run through the LER's drive motors, beside the LSOS formula
  vehicle_file: ../../vehicle/models/ler.yaml
comms:
  enabled: true
  base_x_m: 0
  base_y_m: 0
# the rover's temperatures: the regolith under it, the battery, avionics,
# radiator and structure nodes, heaters drawing from the battery
thermal:
  enabled: true
  spinup_lunations: 40   # within 0.01 K of the default 100 here, in a fifth of the time (sweeps run it 100 times)
