# Apollo Lunar Roving Vehicle (LRV, Apollo 15-17, 1971-72), loaded with its
# crew of two and their payload. Sources:
#   [H] LRV Operations Handbook, Boeing LS006-002-2H, NASA contract NAS8-25145, April 1971;
#   [P] Apollo 15 Press Kit, NASA release 71-119K, "Lunar Roving Vehicle" section, July 1971;
#   [R] Apollo 15 Mission Report, NASA MSC-05161, December 1971, section 9 (the LRV's performance);
#   [W] V. Asnani, D. Delap, C. Creager, "The development of wheels for the Lunar Roving Vehicle",
#       NASA/TM-2009-215798, 2009.
# Each number says where it comes from: [sourced] with its source, or [assumed] an engineering estimate.
name: lrv
description: Apollo LRV, four wire-mesh wheels, double Ackermann steering, a series-wound DC motor per wheel
templates:
  chassis: rigid_chassis_with_cabin   # the crew and payload ride on the chassis as one rigid body
  suspension: double_wishbone         # [sourced, H] parallel upper and lower arms per wheel, torsion bar and damper
  steering: double_ackermann          # [sourced, H, P] front and rear Ackermann steering, opposite
  drive: dc_motor_gearbox
chassis:
  mass_kg: 166             # [sourced, P] 210 kg empty (463 lb) less four wheels with their drives (44 kg, below)
  inertia_xx_kg_m2: 230    # [assumed] roll, chassis with crew and payload (652 kg), box of 3.0 x 1.8 x 1.0 m
  inertia_yy_kg_m2: 540    # [assumed] pitch
  inertia_zz_kg_m2: 660    # [assumed] yaw
  cg_height_m: 0.70        # [assumed] seated crew above a 0.36 m clearance
  length_m: 2.6            # [assumed] collision box of chassis, seats and crew, inside the 3.1 m [sourced, P] overall length
  width_m: 1.55            # [assumed] between the wheels (track less a wheel width and margin)
  height_m: 0.75           # [assumed] up to 1.11 m, below the 1.14 m [sourced, P] overall height
  belly_clearance_m: 0.36  # [sourced, P] 14 in (0.36 m) ground clearance, loaded
cabin:
  mass_kg: 490             # [sourced, P] payload 490 kg (1080 lb): two suited astronauts, equipment and samples;
                           # loaded total 700 kg [sourced, P] = 166 + 490 + 4 x 11
geometry:
  axles: 2                 # [sourced, P] four wheels
  wheelbase_m: 2.29        # [sourced, P] 7.5 ft (90 in)
  track_m: 1.83            # [sourced, P] 6 ft
  wheel_radius_m: 0.409    # [sourced, W] 32.2 in (0.818 m) diameter, woven zinc-coated steel wire; modelled rigid
  wheel_width_m: 0.23      # [sourced, W] 9 in
  wheel_mass_kg: 11        # [assumed] the wheel (5.4 kg, 12 lb [sourced, W]) with its traction drive and brake
suspension:
  ground_link_m: 0.20      # [assumed] chassis pivot spacing of the two arms
  lower_link_m: 0.45       # [assumed]
  upright_m: 0.25          # [assumed]
  upper_link_m: 0.42       # [assumed]
  spring_stiffness_N_m: 7000    # [assumed] the torsion bar at the wheel: ~1 Hz bounce per corner at lunar weight (175 kg)
  damping_N_s_m: 700       # [assumed] ~0.3 of critical
  spring_mount_fraction: 1.0    # [assumed] the torsion bar acts at the wheel
  ride_height_min_m: 0.36  # [sourced, P] no ride-height control: one ride height, the loaded clearance
  ride_height_max_m: 0.36  # [sourced, P] as the min
  ride_height_nominal_m: 0.36   # [sourced, P] as the min
steering:
  steered_axles: all       # [sourced, H] front and rear (either could be decoupled; not modelled)
  max_angle_deg: 27.7      # [assumed] the inner front wheel's angle when the turn's centre is 3.1 m from the
                           # vehicle's centre, the tightest turn: "turning radius 10 ft (3.1 m)" [sourced, P]
  max_rate_deg_s: 25       # [assumed]
drive:
  speed_kp_V_s_rad: 10     # [assumed] the hand controller's speed command closed on the wheel's odometry
  speed_ki_V_rad: 40       # [assumed]
  integral_limit_rad: 1.0  # [assumed]
drive_motor:
  winding: series          # [sourced, P] "a 0.25-horsepower series-wound DC motor" in each wheel
  field_inductance_H: 0.00415   # [assumed] with the resistance: 0.25 hp (190 W) [sourced, P] at 10,000 rpm [sourced, P]
                                # from 36 V at 80 % efficiency (6.6 A): L i^2 = 0.181 N m, 36 V = i (R + L w)
  resistance_ohm: 1.1      # [assumed] see field_inductance_H
  damping_N_m_s: 1.0e-6    # [assumed]
  rotor_inertia_kg_m2: 5.0e-5   # [assumed]
  max_voltage_V: 36        # [sourced, P] two 36 V silver-zinc batteries of 121 Ah each
  max_current_A: 30        # [assumed] the drive controller's limit
  gear_ratio: 80           # [sourced, P] 80:1 harmonic drive
  gear_efficiency: 0.8     # [assumed] a harmonic drive
steer_motor:
  winding: series          # [sourced, P] a 0.1 hp series-wound DC motor steers each axle (the steer joints are a servo here)
  field_inductance_H: 0.01 # [assumed]
  resistance_ohm: 2.0      # [assumed]
  damping_N_m_s: 1.0e-6    # [assumed]
  rotor_inertia_kg_m2: 2.0e-5   # [assumed]
  max_voltage_V: 36        # [sourced, P]
  max_current_A: 5         # [assumed]
  gear_ratio: 200          # [assumed]
  gear_efficiency: 0.8     # [assumed]
limits:
  max_speed_m_s: 3.6       # [sourced, R] about 13 km/h top speed on the level (Apollo 15-17 reached 12-18 km/h)
  max_yaw_rate_rad_s: 0.6  # [assumed]
  max_accel_m_s2: 0.5      # [assumed]
  max_jerk_m_s3: 2.0       # [assumed]
  max_slope_deg: 25        # [sourced, P] designed to climb and descend slopes of 25 deg
