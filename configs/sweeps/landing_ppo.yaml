# Search space for configs/landing_ppo.yaml (python -m training.sweep, docs/agents.md "Sweeps").
# Each key is a dotted config key, applied as training.train's --set; the objective is the
# periodic evaluation's score that best_model is chosen by (the task return on eval.scenario).
# Reward weights are not searched: they change the score's own scale.
params:
  algo_kwargs.learning_rate: {type: float, low: 1.0e-5, high: 3.0e-4, log: true}
  algo_kwargs.n_epochs: {type: int, low: 3, high: 15}
  algo_kwargs.clip_range: {type: categorical, choices: [0.05, 0.1, 0.2]}
  algo_kwargs.gae_lambda: {type: float, low: 0.9, high: 0.99}
  policy.log_std_init: {type: float, low: -4.0, high: -1.5}
  residual.scale: {type: categorical, choices: [0.05, 0.1, 0.2]}
sampler: {type: tpe, seed: 0, n_startup_trials: 8}
pruner: {type: median, n_startup_trials: 4, n_warmup_steps: 1}
