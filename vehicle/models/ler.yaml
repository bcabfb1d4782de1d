# Lunar Electric Rover (LER, later the Space Exploration Vehicle): the
# pressurised rover of seed 000 section III, modelled with six wheels as in
# LSOS. Each number says where it comes from:
#   [sourced] a public NASA figure;  [assumed] an engineering estimate.
name: ler
description: pressurised six-wheel rover; UPR chassis plus a rigid cabin
templates:
  chassis: rigid_chassis_with_cabin
  suspension: double_wishbone
  steering: corner_revolute
  drive: dc_motor_gearbox
chassis:
  mass_kg: 1300            # [assumed] the UPR chassis without wheels (see upr.yaml)
  inertia_xx_kg_m2: 2600   # [assumed] roll, chassis with cabin, box of 4.5 x 3.0 x 2.5 m
  inertia_yy_kg_m2: 4300   # [assumed] pitch
  inertia_zz_kg_m2: 5200   # [assumed] yaw
  cg_height_m: 1.3         # [assumed]
  length_m: 4.5            # [assumed] collision box of chassis and cabin
  width_m: 2.2             # [assumed] between the wheels (track 2.8 m less a wheel width and margin)
  height_m: 2.5            # [assumed]
  belly_clearance_m: 0.5   # [assumed] at nominal ride height
cabin:
  mass_kg: 1400            # [assumed] so that the vehicle totals 3000 kg [sourced: NASA LER fact sheet, about 6600 lb]
geometry:
  wheelbase_m: 3.4         # [assumed]
  track_m: 2.8             # [assumed]
  wheel_radius_m: 0.45     # [assumed]
  wheel_width_m: 0.30      # [assumed]
  wheel_mass_kg: 50        # [assumed] wheel, hub motor and gearbox
suspension:
  ground_link_m: 0.30      # [assumed] chassis pivot spacing
  lower_link_m: 0.70       # [assumed]
  upright_m: 0.40          # [assumed]
  upper_link_m: 0.65       # [assumed]
  spring_stiffness_N_m: 30000   # [assumed] ~1.4 Hz bounce per corner at lunar weight
  damping_N_s_m: 3000      # [assumed] ~0.3 of critical
  spring_mount_fraction: 0.6    # [assumed] adjustable mount along the upper link
  ride_height_min_m: 0.35  # [assumed] the chassis can be lowered (crew egress)
  ride_height_max_m: 0.85  # [assumed] and raised (obstacle clearance)
  ride_height_nominal_m: 0.55   # [assumed]
steering:
  max_angle_deg: 100       # [assumed] past 90 deg: the LER can crab sideways [sourced: NASA LER, "crab-style" driving]
  max_rate_deg_s: 45       # [assumed]
drive_motor:
  resistance_ohm: 0.2      # [assumed] with the current limit: 1380 N m at the wheel, enough for the LER to
                           # leave its own ruts on Earth sand in the field trials (the soil tests drive it there)
  torque_constant_N_m_A: 0.08    # [assumed] no-load 600 rad/s at 48 V
  back_emf_constant_V_s: 0.08    # [assumed] equal to Kt in SI units
  damping_N_m_s: 2.0e-5    # [assumed]
  rotor_inertia_kg_m2: 3.0e-4    # [assumed]
  max_voltage_V: 48        # [assumed]
  max_current_A: 240       # [assumed] the stall current at 48 V
  gear_ratio: 80           # [assumed] 2.78 m/s at ~490 rad/s of motor speed
  gear_efficiency: 0.9     # [assumed]
steer_motor:
  resistance_ohm: 1.0      # [assumed]
  torque_constant_N_m_A: 0.05    # [assumed]
  back_emf_constant_V_s: 0.05    # [assumed]
  damping_N_m_s: 1.0e-5    # [assumed]
  rotor_inertia_kg_m2: 1.0e-4    # [assumed]
  max_voltage_V: 48        # [assumed]
  max_current_A: 10        # [assumed]
  gear_ratio: 400          # [assumed]
  gear_efficiency: 0.8     # [assumed]
limits:
  max_speed_m_s: 2.78      # [sourced] about 10 km/h top speed (NASA LER fact sheet)
  max_yaw_rate_rad_s: 0.5  # [assumed]
  max_accel_m_s2: 0.3      # [assumed]
  max_jerk_m_s3: 1.0       # [assumed]
  max_slope_deg: 20        # [assumed] the limit the issue gives for LSOS's navigation; seed 000 itself chose its
                           # paths to avoid "steep and rough terrain" (V.B) and puts Shackleton's outer slopes at 20-30 deg (II.B)
