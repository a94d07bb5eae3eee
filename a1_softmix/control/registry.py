"""Imports every controller module so each registers itself. Add new ones here."""

from a1_softmix.control import foot_force, ik, joint_position, torque  # noqa: F401

try:  # the MPC baseline
    from a1_softmix.control.mpc import controller as _mpc  # noqa: F401
except ImportError:  # pragma: no cover - only while the MPC package is absent
    pass
