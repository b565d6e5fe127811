# MagLaunch/Landing-v1 task settings: the UAV flies its own autopilot approach
# (envs/autopilot.py) from a trimmed start (configs/scenarios/v1/); the cart learns its state
# through a telemetry link (envs/telemetry.py). Every other key is landing.yaml's (`base`);
# the environment kwargs `config={...}` override keys.
base: landing
world: v1
physics: gabriel-flight       # gabriel with the UAV's induced drag (configs/physics/gabriel-flight.yaml)
time_limit_s: 30.0            # approaches last up to about 20 s (a slow UAV into a headwind)
contact: platform             # the skid pads on the compliant platform, friction, latch (docs/model.md)

kalman:                       # the kalman baseline's estimator (agents.landing_baselines.Kalman, docs/agents.md; tuned on degraded-train and distribution)
  jerk_psd_along_m2ps5: 0.6   # process noise: white jerk of the UAV's contact point along the track, its spectral density [m^2/s^5]
  jerk_psd_height_m2ps5: 15.0 # ... and in height [m^2/s^5] (the flare changes the sink fast: the height follows its samples closely)
  accel_prior_mps2: 2.0       # 1 sigma of the UAV's acceleration before the samples show it [m/s^2]
  position_noise_m: link      # measurement noise, 1 sigma [m]: "link" = the episode's telemetry noise, plus the cart's sensor noise where the scenario turns it on; or a number
  height_noise_m: link        # ... of the height [m]
  velocity_noise_mps: link    # ... of the velocity, per axis [m/s]
  noise_floor_m: 0.005        # the least measurement noise the filter assumes (an ideal link is not exact to it) [m]
  noise_floor_mps: 0.01       # ... for the velocity [m/s]
  lead_s: lag                 # predicted past the sample's age by this [s]: "lag" = the speed loop's time constant, cart mass / kp
  horizon_ages: 0.0           # the guidance's time to go is at least this many ages of the data (age + sensor delay) ...
  min_time_to_go_s: 0.16      # ... and at least this [s]: the law's gains stop growing there
  margin_s: 0.35              # the law converges this long before the predicted touchdown, then holds the UAV's speed [s]
  aim_m: 0.02                 # where P should come down, along the track from the platform's centre [m]
  aim_speed_mps: 0.0          # the UAV's speed over the cart's it should come down with, along the track [m/s]

autopilot:                    # envs.autopilot.AutopilotConfig; scenarios override per approach
  flare_height_m: 1.5         # where the exponential flare begins (height of P above the platform)
  touchdown_sink_mps: 0.3     # its target sink rate at touchdown (ArduPilot TECS_LAND_SINK 0.25)
  path_gain_ps: 1.0           # climb-rate command per metre of glide-path error
  climb_kp_radspm: 0.2        # pitch command per m/s of climb-rate error
  climb_ki_radpm: 0.15        # ... per metre of its integral
  pitch_kp: 2.0               # elevator per rad of pitch error [rad/rad]
  pitch_kd_s: 0.08            # elevator per rad/s of pitch rate
  pitch_limit_rad: 0.35      # pitch command limit, either way [rad]
  airspeed_kp_Nspm: 2.0       # thrust per m/s of airspeed error [N s/m]
  airspeed_ki_Npm: 1.0        # ... per metre of its integral
  lateral_omega_radps: 3.0    # cross-track loop: a = -omega^2 y - 2 zeta omega dy/dt
  lateral_zeta: 1.0           # its damping ratio
  bank_limit_rad: 0.4         # bank limit [rad]
  roll_kp: 3.0                # aileron per rad of bank error
  roll_kd_s: 0.06             # aileron per rad/s of roll rate
  wings_level_height_m: 0.5   # below this the bank limit narrows ...
  wings_level_bank_rad: 0.05  # ... to this at the platform
  rollout_elevator_rad: 0.1   # after touchdown: about the elevator that holds the UAV level on the platform, a little nose down
  error_window_m: 20.0        # tracking errors are recorded below this height of P
