# @package _global_
# Table IV: dash on flat ground, proposed vs hybrid (the position-only mix, seed 1 only:
# `+task=dash controller=position_only`).
#   python -m a1_softmix.train -m +experiment=table4 seed=1,2,3
defaults:
  - /task: dash
hydra:
  sweeper:
    params:
      terrain: flat
      controller: proposed,hybrid
