# @package actuator
# The A1's motors as DC motors with a torque-speed curve (the default).
# Source: Isaac Lab's UNITREE_A1_CFG (isaaclab_assets/robots/unitree.py): DCMotorCfg on every
# leg joint with effort_limit = saturation_effort = 33.5 N·m and velocity_limit = 21 rad/s,
# from the A1 spec sheet. A joint gives 33.5 N·m at standstill and nothing at 21 rad/s in the
# direction it turns (braking torque stays available); PyBullet clamps joint speed at 21 rad/s.
# Why not the URDF's numbers: with them (55 N·m, 28.6 rad/s) a dash policy ran 8.5 m/s of real
# ground, with this model 3.2 m/s, the A1's advertised top speed (shared/FACTS.md).
name: a1_motor
effort_limit: [33.5, 33.5, 33.5]        # hip, thigh, calf [N·m]
velocity_limit: [21.0, 21.0, 21.0]      # no-load speed [rad/s]
saturation_effort: [33.5, 33.5, 33.5]   # stall torque of the curve [N·m]
# Motor rotor inertia per joint [kg·m²], as geared rotor links (a1_softmix/sim/rotors.py).
# Unitree's own MuJoCo model of the A1 (unitreerobotics/unitree_mujoco, data/a1/xml/a1.xml)
# and MuJoCo Menagerie's give 0.01; the URDF, and Isaac Gym in the paper's setup, none. Off by
# default: they cost 1.5x per training iteration (2.5x the physics), and they do not bring the
# dash under the 4 m/s bound: replayed on them the 5.8 m/s dash policy runs 4.6 m/s, and a dash
# policy trained on them runs 4.1 m/s by iteration 550 of 2000 (results/probes/README.md). `actuator.armature=0.01` turns them on;
# PyBullet's joint clamp is then lifted (it would hold the rotors too), the curve limits the legs.
armature: 0.0
braking: false                          # the curve stops at 0 past the no-load speed
curve_speed: start                      # the curve at the substep's start speed
joint_speed_clamp: null                 # derived: the smallest velocity_limit (sim/actuator.py)
