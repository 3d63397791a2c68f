# @package _global_
# Paper Table "Simulation results and ablations", row 5: \method{} stage~2
defaults:
  - override /regime: free_kick
# Budget: S1 (robonaldo): train.max_iterations; S2 (robonaldo): train.max_iterations.
experiment:
  row: stage2_free_kick
  order: 5
  label: "\\method{} stage~2"
  nominal: true             # bold in the paper's table: the nominal policy of its regime
  section: main_free_kick
  regime: free_kick
  chain: [{stage: 1, method: robonaldo, ablation: none}, {stage: 2, method: robonaldo, ablation: none}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 28.8, success_10: 65.5, shot_error: 0.899, peak_speed: 14.792, contact: 82.1, alive: 100.0, success_05_std: 1.3, success_10_std: 0.6, shot_error_std: 0.012, peak_speed_std: 0.011, contact_std: 0.3, alive_std: 0.0}
