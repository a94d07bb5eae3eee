# @package actuator
# The A1's motors as DC motors with a torque-speed curve (the default).
# Source: Isaac Lab's UNITREE_A1_CFG (isaaclab_assets/robots/unitree.py): DCMotorCfg on every
# leg joint with effort_limit = saturation_effort = 33.5 N·m and velocity_limit = 21 rad/s,
# from the A1 spec sheet. A joint gives 33.5 N·m at standstill and nothing at 21 rad/s in the
# direction it turns (braking torque stays available); every engine holds the joints at 21 rad/s
# (PyBullet natively, MuJoCo by emulation: sim/actuator.py).
# Why not the URDF's numbers (55 N·m, 28.6 rad/s): more power than an A1's motor has
# (docs/physics-audit.md has the measured dash speeds under each).
name: a1_motor
effort_limit: [33.5, 33.5, 33.5]        # hip, thigh, calf [N·m]
velocity_limit: [21.0, 21.0, 21.0]      # no-load speed [rad/s]
saturation_effort: [33.5, 33.5, 33.5]   # stall torque of the curve [N·m]
# Motor rotor inertia per joint [kg·m²] (MuJoCo's joint armature, PyBullet's geared rotor links).
# Unitree's own MuJoCo model of the A1 (unitreerobotics/unitree_mujoco, data/a1/xml/a1.xml) and
# MuJoCo Menagerie's give 0.01; the URDF, and Isaac Gym in the paper's setup, none: off here, as
# the tables were trained. With rotors PyBullet's joint clamp is lifted (it would hold the rotors
# too) and the curve limits the legs. What rotors did to the dash: docs/physics-audit.md.
armature: 0.0
braking: false                          # the curve stops at 0 past the no-load speed
curve_speed: start                      # the curve at the substep's start speed
joint_speed_clamp: null                 # derived: the smallest velocity_limit (sim/actuator.py)
