name: tailwind
description: The nominal approach with a steady 3 m/s tailwind.
uav: {ahead_m: 15.0, altitude_m: 10.0, airspeed_mps: 21.0, flight_path_rad: -0.035,
      pitch_rad: 0.0, thrust_N: 1.8}
wind: {steady_mps: [3.0, 0.0, 0.0]}
