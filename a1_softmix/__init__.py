"""a1_softmix: learned soft mixing of low-level controllers for a Unitree A1 in PyBullet."""

__version__ = "0.1.0"
