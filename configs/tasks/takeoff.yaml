# MagLaunch/Takeoff-v0 task settings (docs/tasks.md, "Take-off"): one decision per episode.
physics: gabriel
physics_dt_s: 0.002
control_period_s: 0.02        # the simulation advances in chunks of this length
after_liftoff_s: 2.0          # the episode simulates until this long after lift-off
max_run_s: 12.0               # no lift-off by then counts as no lift-off

action:                       # each action component is mapped from [-1, 1] to its range
  thrust_N: [0.0, 5.0]        # UAV engine thrust (constant)
  pitch_rad: [0.0, 0.08]      # UAV pitch on the platform
  motor_force_N: [20.0, 180.0]  # cart motor force until lift-off (clipped to the context's limit)

context:                      # drawn per episode, uniform (scenario "default")
  uav_mass_kg: [1.3, 1.7]
  wind_along_mps: [-5.0, 5.0] # wind velocity along the direction of travel: negative = headwind
  track_length_m: [15.0, 120.0]
  motor_force_limit_N: [40.0, 180.0]

reward:
  run_length: 1.0             # -w * (run to lift-off) / 100 m
  load_factor: 0.5            # -w * (peak UAV load factor - 1)
  no_liftoff: 5.0             # -w when the UAV has not lifted off within the usable track
  sink: 2.0                   # -w when it sinks below its lift-off height afterwards
  box_contact: 5.0            # -w when a support box touches the rails (cart pitched into them)
  crash: 10.0                 # -w when the UAV touches the ground after lift-off (it sank 0.3 m below the rails): the aircraft is lost, worse than a launch not made
