# @package _global_
# Paper Table "Simulation results and ablations", row 11: \method{} stage~3
defaults:
  - override /regime: moving
# Budget: S1 (robonaldo): train.max_iterations; S2 (robonaldo): train.max_iterations; S3 (robonaldo): train.max_iterations.
experiment:
  row: stage3_moving
  order: 11
  label: "\\method{} stage~3"
  nominal: true             # bold in the paper's table: the nominal policy of its regime
  section: main_moving
  regime: moving
  chain: [{stage: 1, method: robonaldo, ablation: none}, {stage: 2, method: robonaldo, ablation: none},
          {stage: 3, method: robonaldo, ablation: none}]
  controller: heuristic   # the paper evaluates its Stage-3 policies with the heuristic planner
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 32.4, success_10: 63.3, shot_error: 1.131, peak_speed: 13.875, contact: 79.2, alive: 98.8, success_05_std: 0.6, success_10_std: 0.6, shot_error_std: 0.004, peak_speed_std: 0.004, contact_std: 0.1, alive_std: 0.1}
