# Evaluation: the training config plus its own run directory beside the training run's.
defaults:
  - config
  - _self_

# The evaluation directory, runs/<scale>/<run>/seed<seed>/eval/<tag>, is chosen by
# a1_softmix.evaluate once it has read the checkpoint's record (evaluate.eval_tag): Hydra's
# own directory is only the scale's folder, where it writes nothing (no .hydra/, no log file).
hydra:
  run:
    dir: runs/${scale}
  sweep:
    dir: runs/${scale}
    subdir: .
