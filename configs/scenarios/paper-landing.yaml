name: paper-landing
description: >
  P2's landing (docs/model.md, "The papers' cases"): 20 m, 21 m/s, thrust 1.96 N, flight path -0.0314 rad,
  pitch 0.03 rad nose down, C_D0 0.0243 for this case; calm. The UAV starts where its calm-air
  touchdown point is the cart's start.
uav: {ahead_m: beneath, altitude_m: 20.0, airspeed_mps: 21.0, flight_path_rad: -0.0314,
      pitch_rad: -0.03, thrust_N: 1.96, drag_coefficient_0: 0.0243}
