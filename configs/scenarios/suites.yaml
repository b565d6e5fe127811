# Named groups of scenarios (tasks.md section 4).
standard: [paper-landing, nominal, fast-low, slow-high, headwind, tailwind, gusty, noisy, late]
paper: [paper-landing]
