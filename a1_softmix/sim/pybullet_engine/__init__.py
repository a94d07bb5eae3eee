"""PyBullet, the default engine and the engine of the paper tables."""
