# Search space for configs/landing_sac.yaml (python -m training.sweep, docs/agents.md "Sweeps").
# The objective is the periodic evaluation's task return; reward weights are not searched.
params:
  algo_kwargs.learning_rate: {type: float, low: 3.0e-5, high: 1.0e-3, log: true}
  algo_kwargs.tau: {type: float, low: 0.001, high: 0.02, log: true}
  algo_kwargs.ent_coef: {type: float, low: 1.0e-4, high: 1.0e-2, log: true}
  algo_kwargs.actor_lr_factor: {type: float, low: 0.03, high: 1.0, log: true}
  residual.scale: {type: categorical, choices: [0.005, 0.01, 0.02, 0.05]}
sampler: {type: tpe, seed: 0, n_startup_trials: 8}
pruner: {type: median, n_startup_trials: 4, n_warmup_steps: 1}
