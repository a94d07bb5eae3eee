"""PyBullet worlds, terrains and the robot state they report."""
