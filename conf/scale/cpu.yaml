# @package _global_
# The CPU scale (default): 64 worlds, the paper's PPO settings and iterations, so 1/64 of the paper's samples per
# stage. The report marks what it trains below the paper's scale.
scale:
  name: cpu
env:
  num_envs: 64
