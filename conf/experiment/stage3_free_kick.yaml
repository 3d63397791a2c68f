# @package _global_
# Paper Table "Simulation results and ablations", row 6: \method{} stage~3
defaults:
  - override /regime: free_kick
# Budget: S1 (robonaldo): train.max_iterations; S2 (robonaldo): train.max_iterations; S3 (robonaldo): train.max_iterations.
experiment:
  row: stage3_free_kick
  order: 6
  label: "\\method{} stage~3"
  section: main_free_kick
  regime: free_kick
  chain: [{stage: 1, method: robonaldo, ablation: none}, {stage: 2, method: robonaldo, ablation: none},
          {stage: 3, method: robonaldo, ablation: none}]
  controller: heuristic   # the paper evaluates its Stage-3 policies with the heuristic planner
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 36.3, success_10: 66.5, shot_error: 1.055, peak_speed: 14.178, contact: 81.1, alive: 99.7, success_05_std: 0.1, success_10_std: 0.2, shot_error_std: 0.012, peak_speed_std: 0.034, contact_std: 0.1, alive_std: 0.1}
