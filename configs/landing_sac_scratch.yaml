# SAC on MagLaunch/Landing-v1 from scratch (issue 22, part 2): no base law on the approach.
# As configs/landing_ppo_scratch.yaml: the learner commands the cart's speed alone until the
# UAV is caught (`residual.approach: learned`, within the track's braking envelope), a fixed
# braking program lands it after capture, the observation carries the guidance rows and a
# miss is graded by its crossing offset. SAC's discount 0.995 (a 200-step horizon; the
# task's shaping discount must equal it).
algo: sac
description: SAC cart policy from scratch on the approach of Landing-v1 (training distribution); braking program after capture.
env:
  id: MagLaunch/Landing-v1
  num_envs: 64
  kwargs: {scenario: default, config: {reward: {gamma: 0.995, miss_per_m: 0.5}, observation: {guidance: true}}}
seed: 0
total_timesteps: 100032
checkpoint_every: 500032
normalize: {obs: true, reward: false, clip_obs: 10.0, clip_reward: 10.0}
policy: {net_arch: [256, 256], activation: relu, log_std_init: -1.0}
residual: {base: intercept, scale: 1.0, envelope: true, approach: learned}
algo_kwargs:
  learning_rate: 0.0003
  buffer_size: 1000000
  learning_starts: 10048
  batch_size: 512
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto
eval: {every: 200064, scenario: "random:123:64", episodes_per_scenario: 1, seed: 10000}
torch_threads: 1
