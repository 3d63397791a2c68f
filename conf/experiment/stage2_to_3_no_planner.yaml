# @package _global_
# Paper Table "Simulation results and ablations", row 14: Stage~2$\!\to\!$3 w/o planner
defaults:
  - override /regime: moving
# Budget: S1 (robonaldo): train.max_iterations; S2 (robonaldo): train.max_iterations; S3 (robonaldo, no_planner): train.max_iterations.
experiment:
  row: stage2_to_3_no_planner
  order: 14
  label: "Stage~2$\\!\\to\\!$3 w/o planner"
  section: ablation_curriculum
  regime: moving
  chain: [{stage: 1, method: robonaldo, ablation: none}, {stage: 2, method: robonaldo, ablation: none},
          {stage: 3, method: robonaldo, ablation: no_planner}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 0.9, success_10: 3.9, shot_error: 3.283, peak_speed: 4.71, contact: 19.1, alive: 18.9, success_05_std: 0.3, success_10_std: 0.3, shot_error_std: 0.024, peak_speed_std: 0.006, contact_std: 1.1, alive_std: 1.0}
