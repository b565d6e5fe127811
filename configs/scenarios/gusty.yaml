name: gusty
description: The nominal approach in moderate Dryden turbulence (MIL-F-8785C).
uav: {ahead_m: 15.0, altitude_m: 10.0, airspeed_mps: 21.0, flight_path_rad: -0.035,
      pitch_rad: 0.0, thrust_N: 1.8}
wind: {turbulence: moderate}
