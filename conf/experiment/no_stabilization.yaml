# @package _global_
# Paper Table "Simulation results and ablations", row 16: W/o stabilization
defaults:
  - override /regime: moving
# Budget: S1 (robonaldo): train.max_iterations; S2 (robonaldo): train.max_iterations; S3 (robonaldo, no_stabilization): train.max_iterations.
experiment:
  row: no_stabilization
  order: 16
  label: "W/o stabilization"
  section: ablation_mechanism
  regime: moving
  chain: [{stage: 1, method: robonaldo, ablation: none}, {stage: 2, method: robonaldo, ablation: none},
          {stage: 3, method: robonaldo, ablation: no_stabilization}]
  controller: heuristic   # the paper evaluates its Stage-3 policies with the heuristic planner
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 15.3, success_10: 25.6, shot_error: 3.107, peak_speed: 12.967, contact: 34.1, alive: 24.4, success_05_std: 0.2, success_10_std: 0.3, shot_error_std: 0.036, peak_speed_std: 0.023, contact_std: 1.0, alive_std: 1.2}
