# @package _global_
# Fig. 6: the velocity policies evaluated with the torque path removed (tau_direct = 0,
# w_tau = 0). The dash policy's: `+task=dash controller=proposed ablation=no_torque`.
#   python -m a1_softmix.evaluate -m +experiment=ablation seed=1,2,3
defaults:
  - /task: velocity
ablation: no_torque
hydra:
  sweeper:
    params:
      terrain: flat,uneven
      controller: proposed
