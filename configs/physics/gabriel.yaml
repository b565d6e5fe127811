# The GABRIEL launcher as the papers state it (docs/model.md, "Parameter sets").
# Every value: {value, unit, source}. Sources: P1 (Brodogradnja force model), P2 (Energies
# 2023, 16(10), 4095), "derived" (computed from other values), "fitted" (to P2's tables or
# figures), or "assumed" with the reason.
name: gabriel
description: Hardware as published (cart 1.4049 kg, UAV 1.5 kg).

environment:
  gravity_mps2: {value: 9.81, unit: m/s^2, source: "assumed: not stated; 9.81 fits P2's tables"}
  sea_level_density_kgpm3: {value: 1.225, unit: kg/m^3, source: "P1, P2"}
  density_height_scale_m: {value: 44300.0, unit: m, source: "P1 density law rho0 (1 - H/44300)^4.256"}
  density_exponent: {value: 4.256, unit: "1", source: "P1 density law"}
  launcher_altitude_m: {value: 0.0, unit: m, source: "P2: launcher at sea level"}
  track_inclination_rad: {value: 0.0, unit: rad, source: "assumed: level base (theta_m/f)"}
  track_tilt_rad: {value: 0.0, unit: rad, source: "assumed: level base (phi_m/f)"}
  ground_depth_m: {value: 0.3, unit: m, source: "assumed: the rail surface 0.3 m above the ground (the track on a low base); a UAV that touches the ground has crashed"}

cart:
  mass_kg: {value: 1.4049, unit: kg, source: "P1, P2"}
  inertia_kgm2:
    value: [[0.02, 0.0, 0.0], [0.0, 0.0364, 0.0], [0.0, 0.0, 0.1491]]
    unit: kg*m^2
    source: "P1, P2 eq. 15 (violates I_x + I_y >= I_z; kept as published)"
  length_m: {value: 0.5, unit: m, source: P1}
  width_m: {value: 0.37, unit: m, source: P1}
  height_m: {value: 0.025, unit: m, source: P1}
  com_offset_m: {value: [0.0, 0.0, 0.0], unit: m, source: "assumed: centre of mass at the geometric centre"}
  box_positions_m:
    # front-right, front-left, rear-right, rear-left; bottom-face centres in the s frame
    value: [[0.20, 0.175, 0.0125], [0.20, -0.175, 0.0125], [-0.20, 0.175, 0.0125], [-0.20, -0.175, 0.0125]]
    unit: m
    source: "assumed: corners, over rails 51 mm wide on a 400 mm base; bottom faces at the frame's underside"
  drag_area_m2: {value: 0.0008, unit: m^2, source: "fitted: attached-phase drag of P2's tables exceeds the UAV's free-flight drag by this much"}

levitation:
  meissner_force_N: {value: 155.7, unit: N, source: "derived: F0 exp(-h0/lambda) carries the unloaded 1.4049 kg cart at h0 = 6.6 mm (all four boxes)"}
  decay_length_m: {value: 0.00272, unit: m, source: "fitted: slope of gap vs lift in P2 Table 1; a 30 mm pole pitch gives 2.4 mm independently"}
  damping_Nspm: {value: 1.0, unit: N*s/m, source: "P1 (printed unit N/m^2); all four boxes; damping ratio about 0.004"}
  lateral_stiffness_per_box_Npm: {value: 850.0, unit: N/m, source: "assumed: 0.3 of the vertical levitation stiffness, typical for field-cooled YBCO guidance"}
  vertical_stiffness_per_box_Npm: {value: 0.0, unit: N/m, source: "assumed: in P1's split the motor's vertical spring carries the flux-trapping vertical stiffness"}
  roll_stiffness_Nmprad: {value: 390.0, unit: N*m/rad, source: "assumed: P1 eq. 9 has a roll moment only"}
  pitch_stiffness_Nmprad: {value: 6700.0, unit: N*m/rad, source: "fitted: the motor pushes at the cart origin, 0.05-0.06 m below the loaded cart's centre of mass, so accelerating pitches it nose up by F h / K; P2 Table 1's lift-off (between 2.6 and 2.7 s) needs about 7.0 kN*m/rad in all, the box springs give about 0.3 (model.md's 2.8 was fitted without that moment; docs/model.md)"}
  contact_stiffness_per_box_Npm: {value: 100000.0, unit: N/m, source: "assumed: keeps the gap from going far negative at box contact (a task failure)"}

motor:
  force_limit_N: {value: 60.0, unit: N, source: "P2: HIWIN LMC A6 continuous force, the force the papers push"}
  peak_force_N: {value: 180.0, unit: N, source: "P2: HIWIN LMC A6 peak force"}
  vertical_stiffness_Npm: {value: 6256.0, unit: N/m, source: "derived: with lambda above it gives P1's 0.07 s vibration period (value lost in P1's print)"}
  equilibrium_gap_m: {value: 0.0066, unit: m, source: "P1: forcer equilibrium gap h0"}
  speed_limit_mps: {value: .inf, unit: m/s, source: "P2: the papers ignore the prototype's 5 m/s rating (their cart reaches 58 m/s)"}

uav:
  mass_kg: {value: 1.5, unit: kg, source: "P1, P2"}
  inertia_kgm2:
    value: [[0.0184, 0.0, 0.0002159], [0.0, 0.0367, 0.0], [0.0002159, 0.0, 0.055]]
    unit: kg*m^2
    source: "P2 eq. 16"
  wing_area_m2: {value: 0.2961, unit: m^2, source: P2}
  span_m: {value: 0.84, unit: m, source: P2}
  chord_m: {value: 0.3525, unit: m, source: "P2 (mean aerodynamic chord)"}
  com_offset_m: {value: [0.0, 0.0, 0.0], unit: m, source: "P2: centre of mass at 25 % MAC, the b origin"}
  mount_position_m: {value: [0.0, 0.0, -0.1], unit: m, source: "P2: UAV reference point 0.1 m above the cart centre"}
  mount_pitch_rad: {value: 0.0, unit: rad, source: "P2: set per case (sim1 0, sim2 0.03, sim3 0.043)"}
  contact_point_m: {value: [0.0, 0.0, 0.04], unit: m, source: "assumed: belly point; rests on the platform plane when attached"}
  skid_points_m:
    # front-right, front-left, rear-right, rear-left: a flat belly skid 0.22 m long, 0.10 m wide
    value: [[0.10, 0.05, 0.04], [0.10, -0.05, 0.04], [-0.12, 0.05, 0.04], [-0.12, -0.05, 0.04]]
    unit: m
    source: "assumed: the belly's skid pads, in the plane of the belly point P (platform contact, Landing-v1)"
  wing_tip_points_m:
    value: [[-0.05, 0.42, 0.0], [-0.05, -0.42, 0.0]]
    unit: m
    source: "P2 span 0.84 m; assumed: the wing in the centre of mass's plane, tips behind the quarter chord (ground strike)"
  thrust_N: {value: 0.0, unit: N, source: "P1 eq. 6: N_b0, set per case"}
  thrust_rate_Nps: {value: 0.0, unit: N/s, source: "P1 eq. 6: dN_b/dt, constant thrust by default"}

aero:
  lift_coefficient_0: {value: 0.0168, unit: "1", source: "fitted to P2 tables"}
  lift_slope_prad: {value: 2.908, unit: 1/rad, source: "fitted to P2 tables (a low-aspect-ratio estimate for AR 2.38 gives 2.93/rad)"}
  drag_coefficient_0: {value: 0.0179, unit: "1", source: "fitted: free-flight drag of P2's tables"}
  induced_drag_factor: {value: 0.0, unit: "1", source: "fitted: k not identifiable from the data"}
  pitch_moment_slope_prad: {value: -1.217, unit: 1/rad, source: "fitted: C_m = -1.217 (alpha - 0.0406) about the CoM, chord reference"}
  zero_moment_alpha_rad: {value: 0.0406, unit: rad, source: "fitted: trim alpha matches P2's 'about 0.04'"}
  pitch_damping: {value: -0.33, unit: "1", source: "fitted: C_mq (per q c / 2V)"}
  side_force_slope_prad: {value: -0.3, unit: 1/rad, source: "assumed: typical small-UAV C_Yb"}
  roll_moment_slope_prad: {value: -0.05, unit: 1/rad, source: "assumed: typical small-UAV C_lb"}
  roll_damping: {value: -0.4, unit: "1", source: "assumed: typical small-UAV C_lp (per p b / 2V)"}
  yaw_moment_slope_prad: {value: 0.05, unit: 1/rad, source: "assumed: typical small-UAV C_nb"}
  yaw_damping: {value: -0.1, unit: "1", source: "assumed: typical small-UAV C_nr (per r b / 2V)"}
  stall_alpha_rad: {value: 0.3, unit: rad, source: "assumed: the linear coefficients are held beyond |alpha| = 0.3 rad (P2's cases stay below 0.2); keeps reversed or steep flow bounded"}
  min_airspeed_mps: {value: 0.5, unit: m/s, source: "assumed: aerodynamic forces fade smoothly to zero below this airspeed (docs/model.md, Force laws)"}
  # control derivatives (the papers give none; their UAV flies with fixed controls):
  # Beard & McLain, Small Unmanned Aircraft (2012), appendix E, Table E.1: the Zagi flying
  # wing, 1.56 kg, S 0.2589 m^2, c 0.3302 m (our UAV: 1.5 kg, 0.2961 m^2, 0.3525 m)
  lift_elevator_prad: {value: 0.5836, unit: 1/rad, source: "scaled from the Zagi (Beard & McLain Table E.1): its C_L_delta_e / C_m_delta_e ratio (0.2724 / -0.3254) applied to the scaled C_m_delta_e below"}
  pitch_moment_elevator_prad: {value: -0.6979, unit: 1/rad, source: "scaled from the Zagi (Beard & McLain Table E.1, C_m_delta_e -0.3254) by the ratio of the pitch stiffnesses C_m_alpha (-1.217 here, -0.5675 there): the same elevator angle per degree of trim alpha"}
  roll_moment_aileron_prad: {value: 0.1682, unit: 1/rad, source: "Zagi (Beard & McLain Table E.1, C_ell_delta_a), span reference"}
  yaw_moment_aileron_prad: {value: -0.00328, unit: 1/rad, source: "Zagi (Beard & McLain Table E.1, C_n_delta_a): slight adverse yaw"}

actuators:
  elevator_limit_rad: {value: 0.35, unit: rad, source: "assumed: +-20 deg, a usual elevator/elevon throw on small UAVs"}
  aileron_limit_rad: {value: 0.35, unit: rad, source: "assumed: +-20 deg"}
  servo_time_constant_s: {value: 0.03, unit: s, source: "assumed: a digital micro servo (about 0.1 s per 60 deg under load) as a first-order lag"}
  thrust_max_N: {value: 8.0, unit: N, source: "assumed: static thrust about half the 14.7 N weight, usual for a 1.5 kg electric UAV"}
  thrust_time_constant_s: {value: 0.1, unit: s, source: "assumed: spin-up of an electric motor and propeller of this size"}

reaction:
  platform_height_m: {value: 0.06, unit: m, source: "assumed: platform plane 0.06 m above the cart origin, so the attached UAV's belly point rests on it"}
  stiffness_Npm: {value: 10000.0, unit: N/m, source: "assumed"}
  damping_normal_Nspm: {value: 120.0, unit: N*s/m, source: "assumed: about 0.7 of critical"}
  damping_tangential_Nspm: {value: 40.0, unit: N*s/m, source: "assumed"}
  rotational_damping_Nmsprad: {value: 0.7, unit: N*m*s/rad, source: "assumed (P1 eq. 17 form)"}
  structural_limit_N: {value: 1000.0, unit: N, source: "assumed: P2's uncontrolled landing implies about 700 N"}
  # the platform contact (contact model 'platform', Landing-v1): the platform's own compliance
  # replaces the papers' capture spring; four skid pads share the papers' 1e4 N/m
  platform_stiffness_Npm: {value: 2500.0, unit: N/m, source: "assumed: a padded platform, per skid point; the four together have the papers' reaction stiffness 1e4 N/m (1.5 mm under the UAV's weight)"}
  platform_damping_spm: {value: 2.0, unit: s/m, source: "assumed: Hunt-Crossley damping F = k d (1 + 1.5 alpha d') (Hunt & Crossley 1975; Marhefka & Orin 1999): no force at first contact, damping ratio about 0.18 for the UAV at rest on the pads; the first peak at 0.5 m/s stays within 8 % of sqrt(k m) v"}
  friction_coefficient: {value: 0.5, unit: "1", source: "assumed: rubber pad on the UAV's plastic skids, dry (0.5-0.8 in the usual friction tables; the lower end)"}
  friction_speed_mps: {value: 0.02, unit: m/s, source: "assumed: Coulomb friction regularised as mu F_n v / sqrt(v^2 + v0^2)"}
  platform_edge_m: {value: 0.01, unit: m, source: "assumed: the support fades linearly over the last 10 mm to the platform's edge (no force jump as a skid slides off)"}
  platform_depth_m: {value: 0.0725, unit: m, source: "derived: from the platform's surface (0.06 m above the cart origin) to the cart frame's underside (0.0125 m below it); a skid point deeper than this is under the cart, not on the platform (a UAV that slid off and is overtaken by the cart); the support fades out over the last platform_edge_m"}
  latch_speed_mps: {value: 0.3, unit: m/s, source: "assumed: the latch closes once two skid pads touch and the UAV moves less than this relative to the platform"}
  latch_tilt_rad: {value: 0.35, unit: rad, source: "assumed: the latch's capture envelope, 20 deg between the UAV's and the platform's normals (the flare attitude at touchdown is 0.10 rad, p99 0.28 rad); a UAV tipped over the platform's edge is not latched"}
  latch_dwell_s: {value: 0.0, unit: s, source: "assumed: ... at once (in the airflow of a moving cart the UAV would otherwise hop on its pads)"}
  latch_stiffness_Npm: {value: 20000.0, unit: N/m, source: "assumed: a mechanical latch holding the UAV's centre of mass"}
  latch_damping_Nspm: {value: 300.0, unit: N*s/m, source: "assumed: about critical for the 1.5 kg UAV on 2e4 N/m"}
  latch_rot_stiffness_Nmprad: {value: 200.0, unit: N*m/rad, source: "assumed: holds the UAV's attitude on the platform (a 5 N*m aerodynamic moment turns it by 1.4 deg)"}
  latch_rot_damping_Nmsprad: {value: 5.0, unit: N*m*s/rad, source: "assumed: about critical for the UAV's inertia"}
  latch_strength_N: {value: 300.0, unit: N, source: "assumed: the latch lets go above this force"}

numerics:
  dt_s: {value: 0.002, unit: s, source: "docs/model.md, Numerics: RK4, omega*dt <= 0.6 for the stiffest mode; metrics move < 0.5 % at 0.5 ms (tested)"}
  control_period_s: {value: 0.02, unit: s, source: "docs/tasks.md, Landing: 50 Hz control"}
