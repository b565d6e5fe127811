# PPO on MagLaunch/Landing-v1 from scratch (issue 22, part 2): no base law on the approach.
# The learner commands the cart's speed alone from the observation until the UAV is caught
# (`residual.approach: learned`, within the track's braking envelope); after capture a fixed
# braking program (the baselines' hold-until-latched, then brake within the track; the
# `intercept` base here only brakes) lands the UAV, as an automatic rollout brake would.
# A v1 approach lasts 200-750 control steps: the discount (and the task's shaping discount,
# which must equal it) is 0.998, a horizon of about 500 steps. The observation carries the
# guidance rows (time to go, predicted miss, closing speed, the UAV's ground speed: functions
# of the observation, envs/landing.py GUIDANCE_NAMES); a miss costs 0.5 more per m of its
# crossing offset and a catch 2 less per m/s of its touchdown speed mismatch, so that a near
# miss and a well matched catch are worth more (the shaping's potentials vanish at the end,
# so without these every miss and every catch weighs the same). 16.8M steps take about
# 15 min with two runs at once on this machine (docs/agents.md, "From scratch").
algo: ppo
description: PPO cart policy from scratch on the approach of Landing-v1 (training distribution); braking program after capture.
env:
  id: MagLaunch/Landing-v1
  num_envs: 256
  kwargs:
    scenario: default
    config:
      reward: {gamma: 0.998, miss_per_m: 0.5, touchdown_speed_per_mps: 2.0}
      observation: {guidance: true}
seed: 0
total_timesteps: 16777216
checkpoint_every: 2097152
normalize: {obs: true, reward: true, clip_obs: 10.0, clip_reward: 10.0}
policy: {net_arch: [64, 64], activation: tanh, log_std_init: -1.0}
residual: {base: intercept, scale: 1.0, envelope: true, approach: learned}
algo_kwargs:
  learning_rate: 0.00015
  n_steps: 128
  batch_size: 2048
  n_epochs: 5
  gamma: 0.998
  gae_lambda: 0.99
  clip_range: 0.2
  ent_coef: 0.0
eval: {every: 1048576, scenario: "random:123:64", episodes_per_scenario: 1, seed: 10000}
torch_threads: 1
