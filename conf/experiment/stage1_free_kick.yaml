# @package _global_
# Paper Table "Simulation results and ablations", row 4: Stage~1 motion tracking
defaults:
  - override /regime: free_kick
# Budget: S1 (robonaldo): train.max_iterations.
experiment:
  row: stage1_free_kick
  order: 4
  label: "Stage~1 motion tracking"
  section: main_free_kick
  regime: free_kick
  chain: [{stage: 1, method: robonaldo, ablation: none}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 2.6, success_10: 9.2, shot_error: 2.835, peak_speed: 1.353, contact: 27.9, alive: 99.9, success_05_std: 0.1, success_10_std: 0.3, shot_error_std: 0.008, peak_speed_std: 0.006, contact_std: 0.6, alive_std: 0.1}
