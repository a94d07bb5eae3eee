# @package env
num_envs: 256
num_workers: 2        # one per core; 0 steps the robots in the main process
worker_timeout_s: 120.0
sim:
  # pybullet (default; the engine of the paper tables) or mujoco (the sim-to-sim check and a
  # faster place to train). Part of a run's recorded physics: a run never resumes under another.
  engine: pybullet
  # Physics step [s]. Not legged_gym's 5 ms: PhysX resolves contacts with offsets, Bullet does
  # not, and at 5 ms a dash policy ran 6.9 m/s of real ground with contact penetration p99
  # 4.0 cm; replayed at 2.5 ms it falls (p99 1.0 cm): a gait of the 5 ms artefacts
  # (results/probes, results/STATUS.md). 2.5 ms halves the physics rate; 1 ms (the
  # motion_imitation A1 setting) would cost 5x.
  dt: 0.0025
  decimation: 8       # policy step 0.02 s; the torque is recomputed every physics step
  spacing: 1.5        # spawn grid [m]
  robots_per_world: 16  # PyBullet (MuJoCo: one world per worker, sim/world.py). 16 per world: 12.7k substeps/s vs 10.3k at 64, 8.9k at 128 (measured)
  solver_iterations: 20
  visual_shapes: false  # meshes only for rendering: 20 MB and 0.35 s per robot otherwise
  # PyBullet's default implicit friction cone lets loaded toes slide (a dash policy skated at
  # 8.3 m/s on it, sim/world.py); false: the pyramid approximation, which holds them. Runs before
  # commit f5efd0c trained with true, at dt 0.005 (evaluate checkpoint=... replays them so).
  cone_friction: false
  # MuJoCo's contacts, chosen so that a standing and a walking A1 sink and push as in PyBullet
  # (shared/FACTS.md, "MuJoCo as a second engine"; tests/test_engines.py holds them together):
  mujoco:
    # MuJoCo's default pyramidal cone is regularised about 50x softer at mu = 5: a standing A1
    # sank 10.5 cm and its toes carried 17.6 N of its 122 N; the elliptic cone holds it.
    cone: elliptic
    impratio: 1.0
    # contact time constant: MuJoCo's default 0.02 s gave 4 cm penetration p99 walking; two
    # physics steps (the smallest MuJoCo allows) gives PyBullet's 0.6-1.6 cm.
    solref_timeconst: 0.005
    iterations: 100     # Newton solver; it stops early once converged
reset_noise:
  joint_pos: 0.05
  yaw: 0.2
  height: 0.02
