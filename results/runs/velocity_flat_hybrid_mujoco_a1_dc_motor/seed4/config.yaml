task:
  name: velocity
  commands:
    vx:
    - 0.3
    - 1.6
    vy:
    - -0.5
    - 0.5
    wz:
    - -0.5
    - 0.5
  rewards:
    track_lin_vel_xy_exp:
      weight: 2.0
      sigma_sq: 0.4
    track_ang_vel_z_exp:
      weight: 1.0
      sigma_sq: 0.4
    lin_vel_z_sq:
      weight: -0.02
    torque_sq:
      weight: -2.5e-05
  clip_at_zero: false
  episode_s: 20.0
  max_tilt_deg: 90.0
terrain:
  name: flat
  friction: 10.0
  restitution: 0.0
  uneven: false
  height_range: 0.05
  grid: 0.2
  margin: 35.0
  seed: 0
  clip_to_plane: true
  plane_z: 0.0
controller:
  name: hybrid
  mix: sum
  granularity: robot
  trainable: true
  pd:
    kp: 55.0
    kd: 2.0
  members:
    joint_position: {}
    torque: {}
actuator:
  name: a1_dc_motor
  effort_limit:
  - 33.5
  - 33.5
  - 33.5
  velocity_limit:
  - 21.0
  - 21.0
  - 21.0
  saturation_effort:
  - 33.5
  - 33.5
  - 33.5
  armature: 0.01
  braking: true
  curve_speed: end
  joint_speed_clamp: 100.0
env:
  num_envs: 256
  num_workers: 1
  sim:
    engine: mujoco
    dt: 0.0025
    decimation: 8
    spacing: 1.5
    robots_per_world: 16
    solver_iterations: 20
    visual_shapes: false
    cone_friction: false
    mujoco:
      cone: elliptic
      impratio: 1.0
      solref_timeconst: 0.005
      iterations: 100
  reset_noise:
    joint_pos: 0.05
    yaw: 0.2
    height: 0.02
  worker_timeout_s: 120.0
train:
  recipe: isaacgymenvs
  max_iterations: 2000
  num_steps_per_env: 24
  save_interval: 50
  torch_threads: 1
  weights_every_steps: 100
  export:
  - jit
  - onnx
  algorithm:
    class_name: a1_softmix.ppo:BoundedPPO
    num_learning_epochs: 5
    num_mini_batches: 4
    clip_param: 0.2
    use_clipped_value_loss: true
    gamma: 0.99
    lam: 0.95
    value_loss_coef: 1.0
    entropy_coef: 0.0
    learning_rate: 0.0003
    schedule: adaptive
    desired_kl: 0.008
    max_grad_norm: 1.0
    bounds_loss_coef: 0.001
    normalize_value: true
  actor:
    class_name: MLPModel
    hidden_dims:
    - 256
    - 128
    - 64
    activation: elu
    obs_normalization: true
    distribution_cfg:
      class_name: GaussianDistribution
      init_std: 1.0
      std_type: scalar
  critic:
    class_name: MLPModel
    hidden_dims:
    - 256
    - 128
    - 64
    activation: elu
    obs_normalization: true
eval:
  num_envs: 64
  num_workers: 2
  seed: 12345
  command: null
  traces: true
  episode_s: null
  redo: false
  trained_engine: null
scale: paper
seed: 4
resume: auto
checkpoint: null
ablation: none
run_name: ${a1.run_name:${task.name},${terrain.name},${controller.name},${env.sim.engine},${actuator.name},${terrain.friction},${terrain.restitution},${a1.arch:${controller.granularity},${train.recipe},${train.actor}}}
