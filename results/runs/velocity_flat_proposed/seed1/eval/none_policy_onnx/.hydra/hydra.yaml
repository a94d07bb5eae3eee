hydra:
  run:
    dir: /work/main/results/runs/velocity_flat_proposed/seed1/eval/none_policy_onnx
  sweep:
    dir: runs/${scale}
    subdir: .
  launcher:
    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '%(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    disable_existing_loggers: false
  env: {}
  mode: RUN
  searchpath: []
  callbacks: {}
  output_subdir: null
  overrides:
    hydra:
    - hydra.run.dir=/work/main/results/runs/velocity_flat_proposed/seed1/eval/none_policy_onnx
    - hydra.mode=RUN
    task:
    - checkpoint=results/runs/velocity_flat_proposed/seed1/policy.onnx
    - eval.num_workers=1
    - +task=velocity
    - terrain=flat
    - controller=proposed
    - controller.granularity=robot
    - seed=1
  job:
    name: evaluate
    chdir: false
    override_dirname: +task=velocity,checkpoint=results/runs/velocity_flat_proposed/seed1/policy.onnx,controller.granularity=robot,controller=proposed,eval.num_workers=1,seed=1,terrain=flat
    id: ???
    num: ???
    config_name: evaluate
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys: []
  runtime:
    version: 1.3.2
    version_base: '1.3'
    cwd: /tmp/evalwt
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /tmp/evalwt/conf
      schema: file
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/main/results/runs/velocity_flat_proposed/seed1/eval/none_policy_onnx
    choices:
      task: velocity
      scale: paper
      eval: default
      train: isaacgymenvs
      env: default
      actuator: a1_motor
      controller: proposed
      terrain: flat
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: stdout
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: basic
      hydra/output: default
  verbose: false
