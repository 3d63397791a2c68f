# @package _global_
# The paper's scale (appendix "Simulation": 4096 parallel environments; with train=default's 1e5 iterations, 9.8e9
# env steps per stage). For a GPU: scale=paper sim=warp device=cuda.
scale:
  name: paper
env:
  num_envs: ${env.paper_num_envs}
