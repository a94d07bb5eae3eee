# @package train
# Recipe "isaacgymenvs": the paper's (section IV: IsaacGymEnvs' PPO), from IsaacGymEnvs
# isaacgymenvs/cfg/train/AnymalPPO.yaml (rl_games a2c_continuous, model
# continuous_a2c_logstd), mapped onto rsl-rl-lib 5.5.1's PPO plus a1_softmix.ppo:BoundedPPO
# (rl_games' bounds loss and value normalisation, which rsl-rl lacks).
# Where the two frameworks define a setting differently, the comment says so.
# Not reproduced: rl_games' shared actor-critic trunk (network.separate: False; rsl-rl
# builds two MLPs), mixed_precision (a GPU fp16 option; we train on CPU in fp32), the
# 32768 minibatch_size (see num_mini_batches) and rl_games' log-sigma parameterisation
# (see actor.distribution_cfg).
recipe: isaacgymenvs
max_iterations: 2000      # the paper's; AnymalPPO's own max_epochs default is 1000
num_steps_per_env: 24     # horizon_length 24
save_interval: 50         # save_frequency 50
torch_threads: 2
weights_every_steps: 100
export: [jit, onnx]       # policy.pt (TorchScript) and policy.onnx (what robot stacks deploy), as Isaac Lab
algorithm:
  class_name: "a1_softmix.ppo:BoundedPPO"   # resolved by rsl-rl's resolve_callable
  num_learning_epochs: 5  # mini_epochs 5
  # minibatch_size 32768 cannot divide our batch (256 robots x 24 steps = 6144 samples,
  # less than one such mini-batch): rsl-rl counts mini-batches, not samples. Kept at
  # 4 mini-batches of 1536 samples.
  num_mini_batches: 4
  clip_param: 0.2         # e_clip 0.2; both also clip the value change by it (clip_value True)
  use_clipped_value_loss: true
  gamma: 0.99
  lam: 0.95               # tau 0.95 (GAE lambda)
  # critic_coef 2. rl_games: c_loss = mean (v - R)^2 (max with the clipped one, no 1/2
  # inside), loss = a_loss + 0.5 * critic_coef * c_loss - ... (a2c_continuous.calc_gradients).
  # rsl-rl: loss = surrogate + value_loss_coef * mean (v - R)^2. So value_loss_coef =
  # 0.5 * 2 = 1.0. rl_games' v and R are normalised (normalize_value); ours are too (below).
  # With rsl-rl's separate actor and critic (grads clipped per network, Adam), this
  # coefficient hardly matters; in rl_games' shared trunk it weights value against policy.
  value_loss_coef: 1.0
  entropy_coef: 0.0       # entropy_coef 0.0
  learning_rate: 3.0e-4   # learning_rate 3e-4, then adapted
  # lr_schedule adaptive, kl_threshold 0.008. Both measure the KL between the rollout policy
  # and the current one, summed over action dims and averaged over the mini-batch, and after
  # every mini-batch divide / multiply the lr by 1.5 when it is above 2x / below 0.5x the
  # target. Differences: rl_games computes KL(new || old), rsl-rl KL(old || new); rl_games
  # applies the new lr to the next mini-batch, rsl-rl to this one; lr bounds rl_games
  # [1e-6, 1e-2], rsl-rl [1e-5, 1e-2].
  schedule: adaptive
  desired_kl: 0.008
  max_grad_norm: 1.0      # truncate_grads True, grad_norm 1.0 (rl_games: one norm over the
                          # whole model; rsl-rl clips actor and critic separately)
  # normalize_advantage True: both normalise advantages over the whole batch (rsl-rl's
  # default normalize_advantage_per_mini_batch false).
  # value_bootstrap True: rsl-rl bootstraps on time-outs (extras["time_outs"]) too.
  bounds_loss_coef: 0.001 # bounds_loss_coef 0.001 on relu(|mu| - 1.1)^2 (a1_softmix.ppo)
  normalize_value: true   # normalize_value True: running mean/std of values and returns;
                          # the critic predicts normalised units (a1_softmix.ppo)
actor:
  class_name: MLPModel
  hidden_dims: [256, 128, 64]   # mlp units [256, 128, 64]
  activation: elu
  obs_normalization: true       # normalize_input True
  distribution_cfg:
    class_name: GaussianDistribution
    # fixed_sigma True with sigma_init 0: a learned, state-independent std starting at 1.0.
    # Our actions are clipped to [-1, 1] per controller slice, so std 1.0 spans the whole
    # range. rl_games learns log(sigma); std_type scalar learns sigma itself (kept so that
    # both recipes' actors have the same parameters and evaluate.py loads either).
    init_std: 1.0
    std_type: scalar
critic:
  class_name: MLPModel
  hidden_dims: [256, 128, 64]
  activation: elu
  obs_normalization: true
