# PPO on MagLaunch/Landing-v0 (training distribution). The default budget is short, for a
# first run of a few minutes; the shipped agents/pretrained/landing-ppo was trained with
# --total-timesteps (README). Hyperparameters (algo_kwargs, policy) apart from the env.
algo: ppo
description: PPO cart policy for Landing-v0 on the training distribution.
env:
  id: MagLaunch/Landing-v0
  num_envs: 1024
  kwargs: {scenario: default}
seed: 0
total_timesteps: 393216          # 6 rollouts of 1024 x 64
checkpoint_every: 131072
normalize: {obs: true, reward: true, clip_obs: 10.0, clip_reward: 10.0}
policy: {net_arch: [64, 64], activation: tanh, log_std_init: -1.0}
algo_kwargs:
  learning_rate: 0.0003
  n_steps: 64
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
eval: {every: 131072, scenario: "random:123:64", episodes_per_scenario: 1, seed: 10000}
torch_threads: 1
