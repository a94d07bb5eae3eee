# @package controller
# Convex-MPC baseline (a1_softmix/control/mpc). Reads the true base state and tracks the
# task's velocity command; consumes no policy action. Its parameters and their defaults
# are MPCController.Params (control/mpc/controller.py), composed in as members.mpc; set
# one with controller.members.mpc.<name>=<value>.
defaults:
  - /controller_params/mpc@members.mpc
  - _self_
name: mpc
mix: sum
trainable: false
