# @package _global_
# Table IV: dash on flat ground: proposed vs hybrid, and the position-only mix (no torque path).
defaults:
  - /task: dash
hydra:
  sweeper:
    params:
      terrain: flat
      controller: proposed,hybrid,position_only
