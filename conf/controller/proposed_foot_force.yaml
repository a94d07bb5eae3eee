# @package controller
# The proposed soft mix with a fourth low-level controller (issue 41): foot-force control,
# tau = -J^T f with f from the policy (control/foot_force.py), a torque-kind member. The
# torque group blends tau_direct, tau_foot_force and PD(q*) by a softmax of learned logits;
# the position group is the paper's (joint targets and IK).
name: proposed_foot_force
mix: soft
granularity: robot   # robot | leg | joint
trainable: true
pd: {kp: 55.0, kd: 2.0}
members:
  joint_position: {}
  ik: {}
  torque: {}
  foot_force: {}
