# @package task
# Paper Sec. III.D.1: velocity command tracking. Velocities in the body frame.
name: velocity
commands:
  vx: [0.3, 1.6]    # [m/s]
  vy: [-0.5, 0.5]   # [m/s]
  wz: [-0.5, 0.5]   # [rad/s]
rewards:
  track_lin_vel_xy_exp: {weight: 2.0, sigma_sq: 0.4}   # alpha_xy, exp_coeff
  track_ang_vel_z_exp: {weight: 1.0, sigma_sq: 0.4}    # alpha_w
  lin_vel_z_sq: {weight: -0.02}                        # alpha_z
  torque_sq: {weight: -2.5e-5}                         # alpha_tau
clip_at_zero: false
episode_s: 20.0
max_tilt_deg: 90.0
