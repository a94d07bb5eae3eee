"""a1_softmix: learned soft mixing of low-level controllers for a Unitree A1 in PyBullet."""

import os as _os

# torch's OpenMP threads otherwise spin after each op and take CPU from the physics
# workers while the learner only waits for them. Must be set before torch loads.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"
