# Named groups of scenarios (docs/tasks.md, "Scenarios and suites").
standard: [paper-landing, nominal, fast-low, slow-high, headwind, tailwind, gusty, noisy, late]
paper: [paper-landing]
