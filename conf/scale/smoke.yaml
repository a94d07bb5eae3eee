# @package _global_
# A tiny run of the same pipeline: a check that every stage runs, not evidence
# (make reproduce SCALE=smoke: a few minutes on 2 cores, into scratch/smoke/).
scale: smoke
env:
  num_envs: 16
train:
  max_iterations: 4
  num_steps_per_env: 16
  save_interval: 2
  weights_every_steps: 4   # smoke runs have only 64 env steps
eval:
  num_envs: 8
  episode_s: 2.0     # evaluation episodes of 2 s instead of 20 s
