# MagLaunch/Landing-v0 task settings (docs/tasks.md, "Landing"). Every weight is documented in
# envs/landing.py (LandingEnv's docstring); environment kwargs `config={...}` override keys.
world: v0                     # Landing-v0 (landing-v1.yaml: v1)
physics: gabriel              # parameter set of envs.physics
physics_dt_s: 0.002           # RK4 step
control_period_s: 0.02        # 50 Hz: 10 physics steps per action
time_limit_s: 20.0            # truncation
success_speed_mps: 0.2        # captured and the cart below this speed: the episode ends (success unless a failure occurred)
box_contact_ends: before_capture  # a box touching the rails ends the episode before capture; after capture it is recorded (failure) and the landing runs on ("always": it ends then too)
contact: point                # the catch: the papers' capture spring-damper at P (v1: the platform contact)
upright_limit_rad: 0.5        # with the platform contact, success needs the UAV's tilt on the platform below this (a nose-high touchdown reaches 0.33)
autopilot: null               # Landing-v1: the UAV's autopilot settings (landing-v1.yaml); v0's UAV flies fixed controls
kalman: null                  # Landing-v1: the kalman baseline's estimator (landing-v1.yaml)

track:
  length_m: 250.0
  cart_start_m: 20.0          # the cart starts at rest this far from the track's beginning
  start_margin_m: 10.0        # usable track for touchdown points: beginning + margin ...
  end_margin_m: 40.0          # ... to end - margin (room to brake from 30 m/s)
  lateral_limit_m: 0.15       # ... and within this of the track axis (the platform is 0.37 m wide)

motor_force_limit_N: 180.0    # the motor's peak rating (HIWIN LMC A6) for the landing's short bursts

control:
  action_mode: speed          # speed: command mapped to speed_range_mps, PI loop; force: direct
  speed_range_mps: [-10.0, 45.0]
  kp_Nspm: 60.0               # PI speed loop, run at the control rate
  ki_Npm: 30.0
  force_limit_N: 180.0        # clip of the motor command (<= motor_force_limit_N)

reward:
  align_position: 1.0         # shaping potential -w (predicted along-track miss at touchdown) / 10 m
  align_speed: 1.0            # shaping potential -w closeness |speed difference| / 5 m/s
  align_height_m: 2.0         # closeness weight h_ref / (h_ref + height of P above the platform)
  gamma: 0.99                 # discount of the potential-based shaping (the learner's gamma)
  force: 0.5                  # per second after touchdown: -w (peak capture force in the step) / 1000 N
  peak_force: 10.0            # -w (rise of the episode's peak capture force) / 1000 N: sums to -w peak / 1000 N
  effort: 0.05                # per second: -w (motor force / limit)^2
  time: 0.0                   # per second: -w
  capture: 10.0               # once, at first contact inside the platform (the UAV is caught)
  box_contact: 1.0            # once, when a support box touches the rails (after capture: mostly the sink rate)
  success: 5.0                # once, at rest with the UAV aboard and no failure
  failure: 10.0               # once, at any other failure (missed platform, track, track end, load)
  miss_per_m: 0.0             # a missed platform costs this much more per m of crossing offset (capped at 50 m): a graded miss
  touchdown_speed_per_mps: 0.0  # a catch is worth this much less per m/s of along-track speed mismatch at touchdown (capped at 10 m/s)

observation:
  clip: 20.0                  # observations are clipped to [-clip, clip] (the Box bounds)
  telemetry_history: 0        # Landing-v1: the k samples the link held before the current one, 5 rows each (docs/tasks.md)
  guidance: false             # Landing-v1: 4 guidance rows computed from the observation (time to go, predicted miss, closing speed, UAV ground speed)
  noise_std:                  # Gaussian sensor noise in physical units, where a scenario turns it on
    rel_x_m: 0.1
    rel_y_m: 0.02
    rel_z_m: 0.05
    rel_vx_mps: 0.2
    rel_vy_mps: 0.05
    rel_vz_mps: 0.1
    uav_pitch_rad: 0.005
    uav_pitch_rate_radps: 0.02
    airspeed_mps: 0.3
    alpha_rad: 0.01
    cart_speed_mps: 0.05
    cart_pitch_rad: 0.0005
    min_gap_m: 0.0001
    contact: 0.0
    track_left_m: 0.1

scenario_pool:                # the training distribution ("default") as a fixed screened pool
  seed: 2026
  size: 2048
