# a1_softmix: top-level config. The task group is chosen on the command line
# (python -m a1_softmix.train +task=velocity terrain=uneven); everything else has a default.
defaults:
  - base_config
  - terrain: flat
  - controller: proposed
  - actuator: a1_motor
  - env: default
  - train: isaacgymenvs
  - eval: default
  - scale: paper
  # log to the console only: the default's <job>.log file would be written into the run
  # directory before the command is checked
  - override hydra/job_logging: stdout
  - _self_

seed: 1
resume: auto   # auto: continue from the last checkpoint if there is one; true: must; false: start over
checkpoint: null
ablation: none

hydra:
  # No .hydra/ from Hydra: it would be written before the command is checked against what the
  # run directory records; a1_softmix.rundir.write_record writes it once the command passed.
  output_subdir: null
  run:
    # Runs are named by their config, so a finished run is found again and resumed.
    dir: runs/${scale}/${run_name}/seed${seed}
  sweep:
    dir: runs/${scale}
    subdir: ${run_name}/seed${seed}
  job:
    chdir: false
