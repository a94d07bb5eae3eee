"""The robot's mass, read from the URDF once for the observations and the MPC."""

import subprocess
import sys

from a1_softmix import observations, robot
from a1_softmix.control.mpc.model import body_model


def test_mass_is_the_urdf_link_masses_summed_by_hand():
    # trunk 4.713 + imu 0.001 + per leg: hip 0.696, shoulder 0.001, upper 1.013, lower 0.166, toe 0.06
    assert robot.mass() == 4.713 + 0.001 + 4 * (0.696 + 0.001 + 1.013 + 0.166 + 0.06)
    assert robot.mass() == 12.458


def test_mass_matches_pybullets_link_masses():
    from a1_softmix.sim.pybullet_engine.bullet import pb

    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(robot.urdf_path(), physicsClientId=cid)
        links = range(-1, pb.getNumJoints(body, physicsClientId=cid))
        total = sum(pb.getDynamicsInfo(body, link, physicsClientId=cid)[0] for link in links)
    finally:
        pb.disconnect(cid)
    assert total == robot.mass()


def test_observations_and_mpc_use_the_same_mass():
    assert observations.ROBOT_WEIGHT == robot.mass() * robot.GRAVITY
    assert body_model().mass == robot.mass()


def test_reading_the_mass_imports_no_physics_engine():
    code = "import sys; from a1_softmix import observations, robot; robot.mass(); print('pybullet' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
