# Monte Carlo over the first 10 km of the Shackleton-Malapert analog (issue
# 11; LSOS §III: "multiple simulations ... with parametric variations"): 100
# runs, each drawing the vehicle mass, the hotel load, the rolling-resistance
# fraction, the speed and the starting state of charge; every run stops
# after 10 km (traverse.stop_after_m) on the same synthetic terrain (cached
# once, by the hash of its parameters) and the same planned route.
#   build/selene sweep tools/scenarios/sweeps/shackleton_malapert_10km.yaml --out runs/sm10
name: shackleton_malapert_10km
description: the lunar analog's first 10 km with LER-like figures varied around their nominal values
scenario: ../shackleton_malapert_analog.yaml
runs: 100
seed: 2021
set:
  log.level: warn
  traverse.stop_after_m: 10000
backend:
  kind: local
parameters:
  power.consumer.mass_kg: {distribution: normal, mean: 3000, sd: 150, low: 2500, high: 3500}
  power.consumer.hotel_load_w: {distribution: uniform, low: 250, high: 400}
  power.consumer.rolling_resistance_fraction: {distribution: lognormal, median: 0.19, sigma: 0.2, low: 0.1, high: 0.35}
  traverse.speed_m_s: {distribution: uniform, low: 0.8, high: 1.2}
  power.battery.initial_soc: {distribution: uniform, low: 0.7, high: 1.0}
figures:
  - sim_time_s
  - distance_m
  - energy_consumed_Wh
  - energy_consumed_motor_model_Wh
  - energy_generated_Wh
  - battery_soc_final
  - los_fraction
  - sun_visible_fraction
