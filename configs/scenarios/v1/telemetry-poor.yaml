name: telemetry-poor
description: >
  The nominal approach as a poor link reports it: 5 Hz updates, 250 ms latency, 5 cm
  position noise (single-band GNSS with RTK corrections in float rather than fixed mode,
  decimetre-grade velocity), 15 % of the samples lost. Why these values: a telemetry radio
  of the SiK / 433 MHz class sharing its air time with the autopilot's other streams sends
  the position at 2-10 Hz, its queue and the ground side add 100-300 ms, and at low
  altitude near a metal track the link drops 10-20 % of its packets; the `telemetry`
  scenario is the good link (15 Hz, 100 ms, RTK fixed 2 cm, 5 %).
approach: {distance_m: 100.0, glide_deg: 4.0, airspeed_mps: 17.0, aim_m: 40.0}
autopilot: {flare_height_m: 1.5, touchdown_sink_mps: 0.3}
wind: {turbulence: none}
telemetry: {rate_hz: 5.0, latency_s: 0.25, position_noise_m: 0.05, height_noise_m: 0.05,
            velocity_noise_mps: 0.1, dropout: 0.15}
