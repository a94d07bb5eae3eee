# @package train
# Recipe "legged_gym": rsl-rl's own PPO defaults (rsl_rl/algorithms/ppo.py, the values
# legged_gym's LeggedRobotCfgPPO uses), rsl-rl-lib 5.5.1 OnPolicyRunner / PPO.
# Actor and critic: separate MLPs [256, 128, 64], ELU (the paper's sizes).
# The settings every run before the isaacgymenvs recipe used (formerly conf/train/ppo.yaml).
recipe: legged_gym
max_iterations: 2000
num_steps_per_env: 24
save_interval: 50
torch_threads: 2
weights_every_steps: 100
export: [jit, onnx]       # policy.pt (TorchScript) and policy.onnx (what robot stacks deploy), as Isaac Lab
algorithm:
  # rsl-rl's PPO: BoundedPPO with its bounds loss and value normalisation off is plain PPO
  # (it only adds the update's thread count, runner.Runner)
  class_name: "a1_softmix.ppo:BoundedPPO"
  num_learning_epochs: 5
  num_mini_batches: 4
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  value_loss_coef: 1.0
  entropy_coef: 0.01
  learning_rate: 0.001
  max_grad_norm: 1.0
  use_clipped_value_loss: true
  schedule: adaptive
  desired_kl: 0.01
actor:
  class_name: MLPModel
  hidden_dims: [256, 128, 64]
  activation: elu
  obs_normalization: true
  distribution_cfg:
    class_name: GaussianDistribution
    init_std: 0.5   # actions span whole joint/torque ranges (no 0.25 action scale): start calmer
    std_type: scalar
critic:
  class_name: MLPModel
  hidden_dims: [256, 128, 64]
  activation: elu
  obs_normalization: true
