name: nominal
description: Mid-range approach in calm air.
uav: {ahead_m: 15.0, altitude_m: 10.0, airspeed_mps: 21.0, flight_path_rad: -0.035,
      pitch_rad: 0.0, thrust_N: 1.8}
