# @package controller
# Joint-position PD only (the legged_gym default interface).
name: joint_pd
mix: soft
granularity: robot
trainable: true
pd: {kp: 55.0, kd: 2.0}
members:
  joint_position: {}
