name: fast-low
description: Corner of the approach envelope - fast, low, steep, nose down, little thrust.
uav: {ahead_m: 0.0, altitude_m: 5.0, airspeed_mps: 24.0, flight_path_rad: -0.06,
      pitch_rad: -0.04, thrust_N: 1.0}
