# SAC on MagLaunch/Takeoff-v0: a contextual bandit (one-step episodes, gamma 0).
# 4096 copies: one step simulates 4096 take-offs as one batch (the physics runs 5 times more
# take-offs per second there than at 256 copies), and SAC takes one gradient step per sample.
# A low entropy target keeps the squashed Gaussian narrow: with SB3's default (-3) the mean
# sat away from the action bounds, where the optimum lies (motor force near its lower end),
# and the policy stalled 9 % short of the per-context optimiser (docs/agents.md).
# The task's reward counts a crash (the UAV on the ground after lift-off) at 10, a lost
# aircraft. The shipped agents/pretrained/takeoff-sac is seed 1's best model (step 204,800,
# by the evaluation on random:7:64, where it beat seed 0's) of
# `python -m training.train --config configs/takeoff_sac.yaml --seeds 0,1` (README); this
# config's own seed is 1, so a plain run of it makes that model.
algo: sac
description: SAC take-off settings policy on the context distribution.
env:
  id: MagLaunch/Takeoff-v0
  num_envs: 4096
  kwargs: {scenario: default}
seed: 1                          # the shipped model's (seeds 0 and 1 trained; 1 won the selection)
total_timesteps: 229376          # 56 steps of 4096 take-offs (57,344 stopped 5 % short)
checkpoint_every: 20480
normalize: {obs: false, reward: false, clip_obs: 10.0, clip_reward: 10.0}
policy: {net_arch: [128, 128], activation: relu}
algo_kwargs:
  learning_rate: 0.001
  buffer_size: 200000
  learning_starts: 4096
  batch_size: 256
  tau: 0.02
  gamma: 0.0
  train_freq: 1
  gradient_steps: 4096         # one update per sample: each sample is a whole simulated take-off
  ent_coef: auto_0.01
  target_entropy: -9.0
# model selection on contexts apart from the test set (evaluation.evaluate on random:123:100)
eval: {every: 8192, scenario: "random:7:64", episodes_per_scenario: 1, seed: 10000}
torch_threads: 1
