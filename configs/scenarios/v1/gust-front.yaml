name: gust-front
description: >
  The nominal approach meeting a discrete gust on short final: MIL-F-8785C's 1-cosine
  gust (3.7.2.4; V/2 (1 - cos(pi x / d)) over the gust length d, V beyond), entered 1-3 s
  before the calm-air touchdown, along the track and vertical, each amplitude's sign drawn
  (head- or tailwind, up- or downdraft). Amplitudes are one standard deviation of the
  standard's low-altitude turbulence between light and moderate (W20 15-30 kt: sigma_w =
  0.1 W20 = 0.77-1.54 m/s; sigma_u = sigma_w / (0.177 + 0.000823 h)^0.4 = 1.9 sigma_w
  at 3 m), lengths 10-40 m (0.6-2.4 s at 17 m/s: the scale of the UAV's flight-path
  response, which the standard asks the gust length to be tuned to).
approach: {distance_m: 100.0, glide_deg: 4.0, airspeed_mps: 17.0, aim_m: 40.0}
autopilot: {flare_height_m: 1.5, touchdown_sink_mps: 0.3}
wind: {turbulence: none}
gust: {along_mps: [1.5, 3.0], down_mps: [0.77, 1.54], length_m: [10.0, 40.0], lead_s: [1.0, 3.0]}
