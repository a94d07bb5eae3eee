# @package actuator
# pybullet_data's a1/a1.urdf <limit effort velocity>, as hard caps: what Isaac Gym reads from a
# URDF (effort clips the drive torque, velocity the joint speed). Full torque at every speed up
# to the cap: 55 N·m x 28.6 rad/s is 1.6 kW a joint, more than an A1's motor has. PyBullet
# clamps all joints of a robot at one speed, the smallest limit: the hips are held at 28.6 rad/s
# too, not their 52.4 (sim/actuator.py).
name: urdf
effort_limit: [20.0, 55.0, 55.0]        # hip, thigh, calf [N·m]
velocity_limit: [52.4, 28.6, 28.6]      # [rad/s]
saturation_effort: null                 # no torque-speed curve
armature: 0.0                           # no rotor inertia (see a1_motor.yaml)
braking: false                          # the curve stops at 0 past the no-load speed
curve_speed: start                      # the curve at the substep's start speed
joint_speed_clamp: null                 # derived: the smallest velocity_limit (sim/actuator.py)
