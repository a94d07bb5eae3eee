# @package _global_
# Fig. 6: the proposed policies evaluated with the torque path removed (tau_direct = 0, w_tau = 0).
#   python -m a1_softmix.evaluate -m +experiment=ablation
defaults:
  - /task: velocity
ablation: no_torque
hydra:
  sweeper:
    params:
      task: velocity,dash
      terrain: flat
      controller: proposed
