# SAC on MagLaunch/Takeoff-v0: a contextual bandit (one-step episodes, gamma 0).
algo: sac
description: SAC take-off settings policy on the context distribution.
env:
  id: MagLaunch/Takeoff-v0
  num_envs: 256
  kwargs: {scenario: default}
seed: 0
total_timesteps: 25600
checkpoint_every: 2560
normalize: {obs: false, reward: false, clip_obs: 10.0, clip_reward: 10.0}
policy: {net_arch: [128, 128], activation: relu}
algo_kwargs:
  learning_rate: 0.001
  buffer_size: 200000
  learning_starts: 512
  batch_size: 256
  tau: 0.02
  gamma: 0.0
  train_freq: 1
  gradient_steps: 256          # many updates per sample: each sample is a whole simulated take-off
  ent_coef: auto
eval: {every: 2560, scenario: "random:123:64", episodes_per_scenario: 1, seed: 10000}
torch_threads: 1
