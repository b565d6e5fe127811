name: mismatch
description: >
  The nominal approach with a plant that departs from the nominal values the baselines
  assume, each factor drawn per episode: the UAV's mass +-20 % (a payload, or none:
  1.2-1.8 kg), the cart's mass +-10 % (fixtures, wear), the motor's force limit 30 % low
  to nominal (a warm motor, a sagging supply), the speed loop's lag 1-2 times its nominal
  time constant (a slower drive), the suspension's stiffness +-15 % (the superconductors'
  field-cooling height and temperature vary between runs) and the cart's drag 1-2 times
  (what the drag area leaves out).
approach: {distance_m: 100.0, glide_deg: 4.0, airspeed_mps: 17.0, aim_m: 40.0}
autopilot: {flare_height_m: 1.5, touchdown_sink_mps: 0.3}
wind: {turbulence: none}
plant: {uav_mass: [0.8, 1.2], cart_mass: [0.9, 1.1], motor_force: [0.7, 1.0],
        speed_loop_lag: [1.0, 2.0], levitation_stiffness: [0.85, 1.15], cart_drag: [1.0, 2.0]}
