# Selene's built-in default scenario: what `tools/start` drives and the first
# thing a new user sees. A 256 m square of synthetic highland terrain at
# 70 S 20 E with the crater and rock statistics of seed 001 (crater density
# N = 0.03 D^-1.8 per m^2 for craters of 2 to 40 m, Surveyor 3 rock counts;
# generated on first use in about a second: terrain.synthetic.*), the Sun
# 13 deg up in the north-west (long shadows, the ground still lit), the Earth
# 17 deg up in the north, the base's habitat and antenna 36 m ahead, and
# the multibody LER on lunar soil. `selene run` drives the loop of
# default_stops.csv on a route planned round the craters; `selene drive` (tools/start) hands the rover to the
# operator's console. Every key not written here takes its default;
# `selene scenario schema` lists them all with units and ranges.
name: default
description: >
  The multibody LER on 256 m of cratered, rocky synthetic terrain at 70 S 20 E
  under a low Sun, beside its base; a 250 m loop in real time at 100 Hz.
time:
  epoch_utc: 2027-01-25T00:00:00Z
  step_s: 0.01
  duration_s: 480
loop:
  mode: realtime
  spin_us: 150
log:
  status_period_s: 5
site:
  lat_deg: -70
  lon_deg: 20
terrain:
  synthetic:
    enabled: true
    seed: 1
    size: 1024
    spacing_m: 0.25
    crater_max_diameter_m: 40
    rock_max_height_m: 0.8
traverse:
  stops_file: default_stops.csv   # a loop past the base; the route planned round craters and rocks
  speed_m_s: 0.8
  capture_radius_m: 2.0
  end_when_complete: true
  plan:
    max_slope_deg: 30
    cell_m: 2
rover:
  model: multibody
  vehicle_file: ../../vehicle/models/ler.yaml
  contact: soil
soil:
  class: lunar_classic
comms:
  enabled: true
  base_x_m: 36
  base_y_m: 10
render:
  window_m: 256
