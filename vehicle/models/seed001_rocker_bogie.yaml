# Seed 001's six-wheel rover on "an articulated passive suspension ...
# connected by free joint, differential joint" (seed 001, section III): a
# rocker-bogie, sized as the class of small lunar rovers it stands for.
# Sources:
#   [S] seed 001 (shared/seeds/001_*.txt): six wheels, rocker-bogie, passive suspension with a differential;
#   [Y] Yutu-2 (Chang'e 4, 2019): about 140 kg, six wheels on a rocker-bogie, up to 200 m/h (CNSA's
#       published mission figures);
#   [P] Pragyan (Chandrayaan-3): about 26 kg, six wheels, 1 cm/s, 50 W of solar power (ISRO mission page, 2023).
# Each number says where it comes from: [sourced] with its source, or [assumed] an engineering estimate.
# Sized as Yutu-2 (the heavier of the two, [Y]); Pragyan [P] is the same layout at a fifth of the mass.
name: seed001_rocker_bogie
description: six-wheel rocker-bogie rover with a differential, Yutu-class, four corner wheels steered
templates:
  chassis: rigid_chassis
  suspension: rocker_bogie          # [sourced, S, Y]
  steering: corner_revolute         # [assumed] the four corner wheels steer (as on Yutu); the middle pair is fixed
  drive: dc_motor_gearbox           # [assumed] a brushed or brushless motor with a gearhead in each wheel
chassis:
  mass_kg: 112             # [assumed] so that the rover totals 140 kg [sourced, Y]: 112 + 6 x 3 + 2 x (3 + 2)
  inertia_xx_kg_m2: 15     # [assumed] roll, box of 1.5 x 1.0 x 0.8 m
  inertia_yy_kg_m2: 27     # [assumed] pitch
  inertia_zz_kg_m2: 30     # [assumed] yaw
  cg_height_m: 0.50        # [assumed]
  length_m: 1.2            # [assumed] the body box
  width_m: 0.80            # [assumed] between the wheels
  height_m: 0.60           # [assumed]
  belly_clearance_m: 0.25  # [assumed]
geometry:
  axles: 3                 # [sourced, S] six wheels
  wheelbase_m: 1.0         # [assumed] front to rear axle, the middle axle halfway
  track_m: 1.0             # [assumed]
  wheel_radius_m: 0.15     # [assumed] 0.3 m wheels
  wheel_width_m: 0.15      # [assumed]
  wheel_mass_kg: 3         # [assumed] wheel with its drive
suspension:
  # the rocker's pivot one third of the way from the bogie's pivot to the
  # front wheel and the bogie's halfway between its wheels: each wheel
  # carries a sixth of the weight at rest
  rocker_pivot_x_m: 0.0        # [assumed]
  rocker_pivot_height_m: 0.25  # [assumed] above the wheel centres
  bogie_pivot_x_m: -0.25       # [assumed]
  bogie_pivot_height_m: 0.10   # [assumed]
  rocker_mass_kg: 3            # [assumed]
  bogie_mass_kg: 2             # [assumed]
  rocker_travel_deg: 30        # [assumed]
  bogie_travel_deg: 45         # [assumed]
differential:
  lever_m: 0.10                # [assumed] the bar differential of the Mars rovers' kind, across the body
  link_m: 0.15                 # [assumed]
  bar_half_length_m: 0.40      # [assumed]
  pivot_distance_m: 0.30       # [assumed]
steering:
  steered_axles: front, rear   # [assumed]
  max_angle_deg: 90            # [assumed] the corner wheels turn to point turns
  max_rate_deg_s: 20           # [assumed]
drive:
  speed_kp_V_s_rad: 20     # [assumed]
  speed_ki_V_rad: 200      # [assumed]
drive_motor:
  winding: permanent_magnet      # [assumed]
  resistance_ohm: 2.0            # [assumed]
  torque_constant_N_m_A: 0.06    # [assumed] no-load 470 rad/s at 28 V
  back_emf_constant_V_s: 0.06    # [assumed]
  damping_N_m_s: 1.0e-6          # [assumed]
  rotor_inertia_kg_m2: 5.0e-8    # [assumed] a 13 mm motor; 0.05 kg m^2 at the wheel through the gear
  max_voltage_V: 28              # [assumed] a 28 V spacecraft bus
  max_current_A: 2.0             # [assumed]
  gear_ratio: 1000               # [assumed] 0.056 m/s at 370 rad/s of motor speed
  gear_efficiency: 0.6           # [assumed] a multi-stage gearhead
steer_motor:
  resistance_ohm: 4.0            # [assumed]
  torque_constant_N_m_A: 0.03    # [assumed]
  back_emf_constant_V_s: 0.03    # [assumed]
  damping_N_m_s: 1.0e-6          # [assumed]
  rotor_inertia_kg_m2: 1.0e-6    # [assumed]
  max_voltage_V: 28              # [assumed]
  max_current_A: 1.0             # [assumed]
  gear_ratio: 1000               # [assumed]
  gear_efficiency: 0.5           # [assumed]
limits:
  max_speed_m_s: 0.0556    # [sourced, Y] 200 m/h
  max_yaw_rate_rad_s: 0.1  # [assumed]
  max_accel_m_s2: 0.05     # [assumed]
  max_jerk_m_s3: 0.5       # [assumed]
  max_slope_deg: 20        # [assumed]
