# P2's take-off tables imply an accelerated mass of 2.4628 kg under 60 N, not the stated
# 1.4049 + 1.5 kg; the landing's momentum exchange points the same way. Everything else is
# the gabriel set (docs/model.md, "Parameter sets").
name: energies2023
description: Calibrated to reproduce P2's tables (cart 0.9628 kg).
base: gabriel

cart:
  mass_kg: {value: 0.9628, unit: kg, source: "fitted: P2 Table 1 accelerates 2.4628 kg under 60 N (about frame 0.8 kg + boxes 0.08 kg + fittings)"}
