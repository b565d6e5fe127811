name: slow-high
description: Corner of the approach envelope - slow, high, shallow and nose up.
uav: {ahead_m: 30.0, altitude_m: 20.0, airspeed_mps: 18.0, flight_path_rad: -0.01,
      pitch_rad: 0.03, thrust_N: 1.0}
