"""Physics: the World protocol (world.py) and its engines (pybullet_engine/, mujoco_engine/), the
grounds (terrain.py), the motors (actuator.py), the URDF read without an engine (urdf.py), and the
robot state they report (state.py)."""
