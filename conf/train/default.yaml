# The paper's scale (appendix "PPO"): up to 1e5 iterations per stage, a checkpoint every 1e3.
max_iterations: 100000
save_interval: 1000
experiment: robonaldo         # project name of the logger; runs of another name are never chained
runs_root: outputs/train      # where training runs live (hydra.run.dir of `train`); run ids are relative to it
