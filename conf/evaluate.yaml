# Evaluation: the training config plus its own run directory beside the training run's.
defaults:
  - config
  - _self_

hydra:
  run:
    dir: runs/${scale}/${run_name}/seed${seed}/eval/${a1.eval_tag:${ablation},${eval.command},${eval.seed}}
  sweep:
    dir: runs/${scale}
    subdir: ${run_name}/seed${seed}/eval/${a1.eval_tag:${ablation},${eval.command},${eval.seed}}
