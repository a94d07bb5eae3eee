# @package eval
# The fixed evaluation protocol: eval.num_envs robots x one 20 s episode, deterministic
# actions, commands from a seeded generator separate from training's, terrain seed fixed.
num_envs: 64
num_workers: 2
seed: 12345
command: null     # [vx, vy, wz] fixes one command for all robots
traces: true
episode_s: null  # null: the task's 20 s
redo: false      # true: evaluate again even if metrics.json is up to date
