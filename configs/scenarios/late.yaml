name: late
description: The nominal approach with the cart starting far behind the touchdown point.
uav: {ahead_m: 30.0, altitude_m: 10.0, airspeed_mps: 21.0, flight_path_rad: -0.035,
      pitch_rad: 0.0, thrust_N: 1.8}
