# Landing-v1's degraded training distribution (`degraded-train` is the task's pool of it,
# `degraded-train:SEED:N` N draws): the approaches of distribution.yaml, each draw with the
# degradations of the `degraded` suite mixed in, every family on independently with its
# odds (off: the ideal link, no sensor noise or delay, the nominal plant, no gust).
base: distribution
link_odds: 0.5                  # a real link, drawn from these ranges (telemetry-poor's at the far end)
rate_hz: [5.0, 25.0]
latency_s: [0.0, 0.25]
position_noise_m: [0.0, 0.05]
height_noise_m: [0.0, 0.05]
velocity_noise_mps: [0.0, 0.1]
dropout: [0.0, 0.15]
sensor_odds: 0.25               # the cart's noisy sensors, one control step late (noisy's)
sensor_noise: true
delay_steps: 1
plant_odds: 0.5                 # a plant off its nominal values, drawn per episode (mismatch's ranges)
plant: {uav_mass: [0.8, 1.2], cart_mass: [0.9, 1.1], motor_force: [0.7, 1.0],
        speed_loop_lag: [1.0, 2.0], levitation_stiffness: [0.85, 1.15], cart_drag: [1.0, 2.0]}
gust_odds: 0.3                  # a discrete gust on short final (gust-front's ranges)
gust: {along_mps: [1.5, 3.0], down_mps: [0.77, 1.54], length_m: [10.0, 40.0], lead_s: [1.0, 3.0]}
