# @package controller
# Convex-MPC baseline (a1_softmix/control/mpc). Reads the true base state and tracks the
# task's velocity command; consumes no policy action. null: read from the URDF.
name: mpc
mix: sum
trainable: false
members:
  mpc:
    # MPC
    horizon: 10              # steps
    mpc_dt: 0.025            # MPC step [s]
    solve_period: 0.01       # one MPC solve every 10 ms (100 Hz), whatever the physics step [s]
    mass: null               # [kg]; null: sum of the URDF link masses (12.458)
    inertia: null            # 3x3 [kg m^2]; null: URDF composite inertia, standing pose
    # roll, pitch, yaw, x, y, z, wx, wy, wz, vx, vy, vz
    weights: [20.0, 20.0, 5.0, 0.5, 0.5, 50.0, 0.5, 0.5, 1.0, 10.0, 10.0, 1.0]
    force_weight: 1.0e-5     # [1/N^2]
    friction: 0.6            # friction pyramid mu
    fz_min: 1.0              # stance normal force bounds [N]
    fz_max: 200.0
    eps_abs: 1.0e-3          # OSQP
    eps_rel: 1.0e-3
    max_iter: 200
    osqp_rho: 0.1
    osqp_scaling: 0
    osqp_check_termination: 5
    # Body
    body_height: 0.26        # trunk COM above the ground [m]
    slope_follow: 1.0        # share of the foot-estimated ground slope the body follows
    max_slope: 0.25          # clip of that roll/pitch reference [rad]
    # Gait (trot)
    swing_time: 0.16         # [s]
    stance_max: 0.30         # stance time at standstill [s]
    stance_min: 0.16         # shortest stance time [s]
    stance_slope: 0.09       # stance shortening [s per m/s]
    # Swing legs
    swing_height: 0.08       # apex clearance over the higher swing end [m]
    early_touchdown: 0.5     # swing progress after which foot contact ends the swing
    reach_speed: 0.5         # late touchdown: toe target sinks this fast [m/s]
    reach_depth: 0.08        # ... down to this far below the foothold [m]
    land_settle: 0.1         # after a reset: stand this long on all four feet [s]
    caught_force: 10.0       # downward ground force that marks a toe caught under the terrain [N]
    caught_lift: 0.06        # a caught toe's target: this far above it [m]
    raibert_gain: 0.1        # foothold velocity feedback [s]
    max_drop: 0.03           # a swing toe's target: at most this far below the toe [m]
    swing_kp: [60.0, 60.0, 60.0]   # [N m/rad]
    swing_kd: [0.8, 0.8, 0.6]      # [N m s/rad]
