# @package _global_
# Table III's MPC column: evaluated, not trained (python -m a1_softmix.evaluate -m +experiment=mpc).
defaults:
  - /task: velocity
  - override /controller: mpc
hydra:
  sweeper:
    params:
      terrain: flat,uneven
