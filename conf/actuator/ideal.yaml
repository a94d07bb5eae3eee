# @package actuator
# The physics of the runs before the actuator models (commit 70948f3 and earlier), kept so old
# policies can be re-evaluated as they were trained: the URDF's effort limits as hard caps and
# PyBullet's default joint speed clamp (maxJointVelocity 100 rad/s), which ignores the URDF's
# velocity limits. The committed dash policies reach 10 m/s under it.
name: ideal
effort_limit: [20.0, 55.0, 55.0]        # hip, thigh, calf [N·m]
velocity_limit: [100.0, 100.0, 100.0]   # PyBullet's default maxJointVelocity [rad/s]
saturation_effort: null
armature: 0.0                           # no rotor inertia (see a1_motor.yaml)
braking: false                          # the curve stops at 0 past the no-load speed
curve_speed: start                      # the curve at the substep's start speed
joint_speed_clamp: null                 # derived: the smallest velocity_limit (sim/actuator.py)
