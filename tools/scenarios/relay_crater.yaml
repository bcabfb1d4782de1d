# Coordinated operations, as LSOS anticipates them: two rovers leave the
# habitat; rover1 drives to the east rim of a 92 m crater and parks there as
# a relay, rover2 drives down to the crater's floor, 10 m below the plain,
# where the rim hides it from the base's antenna. Once a simulated second
# each rover's link to the base is judged by a terrain ray and a free-space
# link budget (comms.link.*): direct while the line is clear, then through
# rover1. report.md says when each had a link and through whom; plan.png
# draws both paths coloured by their link; links.csv has every sample.
# Synthetic terrain (seed 19: the crater at -46, -86) at 85 S under a low
# Sun, both rovers the multibody LER on lunar soil.
name: relay_crater
description: >
  Two multibody LERs and the habitat at 85 S: rover1 parks on a crater's rim
  as a relay while rover2 drives down to the floor out of the base's sight.
time:
  epoch_utc: 2027-01-25T00:00:00Z
  step_s: 0.01
  duration_s: 300
loop:
  mode: batch
site:
  lat_deg: -85
  lon_deg: 20
terrain:
  synthetic:
    enabled: true
    seed: 19
    size: 768
    spacing_m: 0.5
    crater_density_c: 0.02
    crater_min_diameter_m: 4
    crater_max_diameter_m: 110
    rock_density_scale: 0.3
    rock_max_height_m: 0.6
traverse:
  speed_m_s: 0.8
  capture_radius_m: 2.0
  end_when_complete: true    # the run ends when both rovers have arrived
rover:
  model: multibody
  vehicle_file: ../../vehicle/models/ler.yaml
  contact: soil
soil:
  class: lunar_classic
power:
  enabled: true
comms:
  enabled: true
assets:
  - {name: hab, type: habitat, x_m: 40, y_m: -90, antenna_height_m: 4}
  - {name: rover1, type: rover, x_m: 30, y_m: -80, yaw_deg: 180, waypoints_file: relay_crater_ridge.csv, relay: true}
  - {name: rover2, type: rover, x_m: 30, y_m: -100, yaw_deg: 180, waypoints_file: relay_crater_floor.csv, via: rover1}
