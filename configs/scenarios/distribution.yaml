# The training distribution of Landing-v0 (docs/tasks.md, "Training distribution"): uniform in each range.
# Draws whose undisturbed UAV would not come down on the usable track are redrawn.
ahead_m: [0.0, 30.0]            # UAV reference point ahead of the cart centre along the track
altitude_m: [5.0, 20.0]         # above the rails
airspeed_mps: [18.0, 24.0]
flight_path_rad: [-0.06, -0.01]
pitch_rad: [-0.04, 0.03]
thrust_N: [1.0, 2.5]
lateral_m: [-0.03, 0.03]
heading_rad: [-0.01, 0.01]
wind_along_mps: [-3.0, 3.0]
wind_across_mps: [-1.0, 1.0]
turbulence: {none: 0.5, light: 0.5}   # Dryden off in half the draws, light in the rest
sensor_noise: false
delay_steps: 0
