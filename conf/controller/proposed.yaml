# @package controller
# The paper's soft mix: q* = w_pos q_joint + (1 - w_pos) q_ik;
# tau = w_tau tau_direct + (1 - w_tau) PD(q*). Weights = sigmoid of network outputs.
name: proposed
mix: soft
granularity: robot   # robot | leg | joint
trainable: true
pd: {kp: 55.0, kd: 2.0}
members:
  joint_position: {}
  ik: {}
  torque: {}
