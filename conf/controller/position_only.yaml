# @package controller
# A trainable mix without the torque path: q* = w_pos q_joint + (1 - w_pos) q_ik, tau = PD(q*).
name: position_only
mix: soft
granularity: robot
trainable: true
pd: {kp: 55.0, kd: 2.0}
members:
  joint_position: {}
  ik: {}
