# A bounded CPU quick-start: `robonaldo train stage=1 train=quick` ends with a checkpoint and a one-line
# summary. Paper PPO settings and the default 64 worlds; see README for its measured wall time.
defaults:
  - default
  - _self_
max_iterations: 200
save_interval: 50
