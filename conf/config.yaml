# RoboNaldo primary config. Groups hold the paper's numbers; see each file's header for its source.
defaults:
  - base_config
  - stage: "1"
  - reward: default
  - dr: default
  - ablation: none
  - method: robonaldo
  - regime: free_kick
  - sim: cpu
  - motion: synth_kick
  - robot: g1
  - scene: soccer
  - _self_

hydra:
  job:
    chdir: false
  run:
    dir: outputs/${hydra.job.name}/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: multirun/${hydra.job.name}/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
