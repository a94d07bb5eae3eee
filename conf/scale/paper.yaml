# @package _global_
# Paper scale: 256 robots, 2000 PPO iterations of 24 steps.
scale: paper
env:
  num_envs: 256
train:
  max_iterations: 2000
