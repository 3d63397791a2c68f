# @package _global_
# Paper Table "Simulation results and ablations", row 12: Stage~0$\!\to\!$2
defaults:
  - override /regime: free_kick
# Budget: S2 (robonaldo): train.max_iterations. 1 trained stage up to stage 2: fewer iterations in all than the full chain's 2.
experiment:
  row: stage0_to_2
  order: 12
  label: "Stage~0$\\!\\to\\!$2"
  section: ablation_curriculum
  regime: free_kick
  # Stage 2 from a random policy (stage.init_from_stage=null): no Stage 1
  chain: [{stage: 2, method: robonaldo, ablation: none}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 0.0, success_10: 0.3, shot_error: 4.302, peak_speed: 4.586, contact: 18.8, alive: 1.2, success_05_std: 0.0, success_10_std: 0.1, shot_error_std: 0.016, peak_speed_std: 0.21, contact_std: 0.5, alive_std: 0.1}
