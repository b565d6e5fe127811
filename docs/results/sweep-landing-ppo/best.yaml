# training.sweep landing_ppo: trial 14, score 14.2935 (from configs/landing_ppo.yaml with {'algo_kwargs.learning_rate': 3.523699967058881e-05, 'algo_kwargs.n_epochs': 15, 'algo_kwargs.clip_range': 0.05, 'algo_kwargs.gae_lambda': 0.9792028820882731, 'policy.log_std_init': -1.7576518093397895, 'residual.scale': 0.05})
algo: ppo
env:
  id: MagLaunch/Landing-v1
  num_envs: 1024
  kwargs:
    scenario: default
seed: 0
total_timesteps: 196608
checkpoint_every: 524288
normalize:
  obs: true
  reward: true
  clip_obs: 10.0
  clip_reward: 10.0
policy:
  net_arch:
  - 64
  - 64
  activation: tanh
  log_std_init: -1.7576518093397895
algo_kwargs:
  learning_rate: 3.523699967058881e-05
  n_steps: 64
  batch_size: 128
  n_epochs: 15
  gamma: 0.99
  gae_lambda: 0.9792028820882731
  clip_range: 0.05
  ent_coef: 0.0
eval:
  every: 65536
  scenario: random:123:64
  episodes_per_scenario: 1
  seed: 10000
pretrain:
  expert: null
  steps: 262144
  epochs: 10
  batch_size: 1024
  learning_rate: 0.001
residual:
  base: intercept
  scale: 0.05
  envelope: false
  approach: correction
torch_threads: 1
description: Residual PPO cart policy on intercept for Landing-v1 (training distribution).
