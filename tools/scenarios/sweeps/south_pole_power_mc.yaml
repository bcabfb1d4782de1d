# Monte Carlo over the LSOS consumer and battery figures of the south-pole
# power traverse (LSOS §III): 100 runs, each drawing the vehicle mass, the
# hotel load, the rolling-resistance fraction and the starting state of
# charge; the energy, battery and traverse figures of the runs summarised.
#   build/selene sweep tools/scenarios/sweeps/south_pole_power_mc.yaml --out runs/sp_mc
name: south_pole_power_mc
description: LER-like power figures varied around their nominal values
scenario: ../south_pole_power.yaml
runs: 100
seed: 2026
set:
  log.level: warn   # the scenario's 2 h: the loop and its science stop
backend:
  kind: local      # workers: the cores this process may use
parameters:
  power.consumer.mass_kg: {distribution: normal, mean: 3000, sd: 150, low: 2500, high: 3500}
  power.consumer.hotel_load_w: {distribution: uniform, low: 250, high: 400}
  power.consumer.rolling_resistance_fraction: {distribution: lognormal, median: 0.05, sigma: 0.25, low: 0.02, high: 0.15}
  power.battery.initial_soc: {distribution: uniform, low: 0.6, high: 0.9}
figures:
  - energy_consumed_Wh
  - energy_consumed_motor_model_Wh
  - drive_motor_energy_Wh
  - energy_generated_Wh
  - battery_soc_final
  - traverse_complete
