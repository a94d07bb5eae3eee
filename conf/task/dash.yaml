# @package task
# Paper Sec. III.D.2: dash. r = max(0, 2 max(0, vx) - wz^2 - 0.02 vz^2 - 2.5e-5 sum tau^2).
# The observation keeps its command slot, filled with zeros.
name: dash
commands:
  vx: [0.0, 0.0]
  vy: [0.0, 0.0]
  wz: [0.0, 0.0]
rewards:
  forward_vel_pos: {weight: 2.0}
  ang_vel_z_sq: {weight: -1.0}
  lin_vel_z_sq: {weight: -0.02}
  torque_sq: {weight: -2.5e-5}
clip_at_zero: true
episode_s: 20.0
max_tilt_deg: 90.0
