# MagLaunch/Landing-v1 task settings: the UAV flies its own autopilot approach
# (envs/autopilot.py) from a trimmed start (configs/scenarios/v1/); the cart learns its state
# through a telemetry link (envs/telemetry.py). Every other key is landing.yaml's (`base`);
# the environment kwargs `config={...}` override keys.
base: landing
world: v1
physics: gabriel-flight       # gabriel with the UAV's induced drag (configs/physics/gabriel-flight.yaml)
time_limit_s: 30.0            # approaches last up to about 20 s (a slow UAV into a headwind)
contact: platform             # the skid pads on the compliant platform, friction, latch (docs/model.md)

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
