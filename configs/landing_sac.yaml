# SAC on MagLaunch/Landing-v0 (training distribution); see landing_ppo.yaml.
algo: sac
description: SAC cart policy for Landing-v0 on the training distribution.
env:
  id: MagLaunch/Landing-v0
  num_envs: 64
  kwargs: {scenario: default}
seed: 0
total_timesteps: 100000
checkpoint_every: 50000
normalize: {obs: true, reward: false, clip_obs: 10.0, clip_reward: 10.0}
policy: {net_arch: [128, 128], activation: relu}
algo_kwargs:
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 8
  ent_coef: auto
eval: {every: 50000, scenario: "random:123:64", episodes_per_scenario: 1, seed: 10000}
torch_threads: 1
