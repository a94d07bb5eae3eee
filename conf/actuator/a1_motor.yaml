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
