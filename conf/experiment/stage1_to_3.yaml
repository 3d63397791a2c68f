# @package _global_
# Paper Table "Simulation results and ablations", row 13: Stage~1$\!\to\!$3
defaults:
  - override /regime: moving
# Budget: S1 (robonaldo): train.max_iterations; S3 (robonaldo): train.max_iterations. 2 trained stages up to stage 3: fewer iterations in all than the full chain's 3.
experiment:
  row: stage1_to_3
  order: 13
  label: "Stage~1$\\!\\to\\!$3"
  section: ablation_curriculum
  regime: moving
  # Stage 3 straight from Stage 1 (init_from=<a stage-1 run>): no Stage 2
  chain: [{stage: 1, method: robonaldo, ablation: none}, {stage: 3, method: robonaldo, ablation: none}]
  controller: heuristic   # the paper evaluates its Stage-3 policies with the heuristic planner
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 1.7, success_10: 6.4, shot_error: 3.453, peak_speed: 4.196, contact: 13.9, alive: 65.3, success_05_std: 0.2, success_10_std: 0.2, shot_error_std: 0.033, peak_speed_std: 0.005, contact_std: 0.8, alive_std: 0.5}
