# @package _global_
# Table III: velocity tracking, flat and uneven, proposed vs hybrid (the MPC: experiment=mpc).
#   python -m a1_softmix.train -m +experiment=table3 seed=1,2,3   (then a1_softmix.evaluate -m ...)
defaults:
  - /task: velocity
hydra:
  sweeper:
    params:
      terrain: flat,uneven
      controller: proposed,hybrid
