"""``pybullet`` imported without its 'pybullet build time' banner on stderr.

Import it as ``from a1_softmix.sim.pybullet_engine.bullet import pb, pybullet_data``, so one-line
error messages stay one line.
"""

from __future__ import annotations

import os
import sys


def _quiet_import():
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet
        import pybullet_data
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet, pybullet_data


pb, pybullet_data = _quiet_import()
