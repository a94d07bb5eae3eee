# @package actuator
# The A1's motors as DC-motor physics: the a1_motor curve (33.5 N·m stall, 21 rad/s no-load;
# Isaac Lab's UNITREE_A1_CFG, from the A1 spec sheet), plus what a real motor has and a clamp
# does not give (sim/actuator.py):
# - rotor inertia 0.01 kg·m² at every leg joint: Unitree's own MuJoCo model of the A1
#   (unitreerobotics/unitree_mujoco, data/a1/xml/a1.xml, joint armature) and MuJoCo
#   Menagerie's unitree_a1 give 0.01; MuJoCo's joint armature, PyBullet's geared rotor links;
# - braking past the no-load speed: tau_max = tau_sat (1 - w/w_max) turns negative there
#   (the back-EMF exceeds the drive voltage), instead of stopping at 0;
# - the curve held within each substep: its slope is a back-EMF damping tau_sat/w_max that the
#   engine integrates over the substep (MuJoCo implicitly; PyBullet explicitly, at the speed
#   the joint is predicted to end the substep with);
# - no joint speed clamp but a safety bound far above the no-load speed.
name: a1_dc_motor
effort_limit: [33.5, 33.5, 33.5]        # hip, thigh, calf [N·m]
velocity_limit: [21.0, 21.0, 21.0]      # no-load speed [rad/s]
saturation_effort: [33.5, 33.5, 33.5]   # stall torque of the curve [N·m]
armature: 0.01                          # [kg·m²], Unitree's and Menagerie's A1 models
braking: true
curve_speed: end
joint_speed_clamp: 100.0                # [rad/s] safety bound (PyBullet's default maxJointVelocity)
