# Named groups of Landing-v1 scenarios. `severe` lies beyond the training range (a
# robustness check with no capture target) and is in `stress`, not in `standard`.
# `degraded`: the worlds that depart from the model the classical controllers assume (a
# poorer link, sensor noise and delay, a plant off its nominal values, a gust on short
# final, severe turbulence); `degraded-train.yaml` mixes them into the training draws.
standard: [paper-landing, nominal, fast-low, slow-high, headwind, tailwind, crosswind, gusty, noisy, telemetry, late]
stress: [severe]
paper: [paper-landing]
degraded: [telemetry, noisy, telemetry-poor, mismatch, gust-front, severe]
