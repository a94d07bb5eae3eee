# @package controller
# Paper IV.B baseline: tau = PD(q_joint) + tau_direct at full weight; no IK, no weights.
name: hybrid
mix: sum
granularity: robot
trainable: true
pd: {kp: 55.0, kd: 2.0}
members:
  joint_position: {}
  torque: {}
