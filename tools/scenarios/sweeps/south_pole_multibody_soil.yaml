# The six-wheel multibody rover on soil over the first 5 min of the
# south-pole loop, with the soil class drawn and every soil parameter
# perturbed within its spread (soil.perturb, seeded by each run's seed).
#   build/selene sweep tools/scenarios/sweeps/south_pole_multibody_soil.yaml --out runs/sp_soil
name: south_pole_multibody_soil
description: wheel-soil figures over the reference soil classes
scenario: ../south_pole_power.yaml
runs: 20
seed: 7
set:
  time.duration_s: 300
  rover.model: multibody
  rover.vehicle_file: ../../../vehicle/models/ler.yaml   # relative to this file
  soil.perturb: true
  log.level: warn
parameters:
  soil.class: {distribution: choice, values: [lunar_classic, grc1, grc3]}
  traverse.speed_m_s: {distribution: uniform, low: 0.5, high: 1.0}
figures:
  - distance_m
  - rover_drive_energy_Wh
  - wheel_sinkage_max_m
  - wheel_slip_mean
  - hazards.tip_margin_min_deg
  - hazards.stall_longest_s
