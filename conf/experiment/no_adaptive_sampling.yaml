# @package _global_
# Paper Table "Simulation results and ablations", row 15: W/o adaptive sampling
defaults:
  - override /regime: moving
# Budget: S1 (robonaldo): train.max_iterations; S2 (robonaldo): train.max_iterations; S3 (robonaldo, no_adaptive_sampling): train.max_iterations.
experiment:
  row: no_adaptive_sampling
  order: 15
  label: "W/o adaptive sampling"
  section: ablation_mechanism
  regime: moving
  chain: [{stage: 1, method: robonaldo, ablation: none}, {stage: 2, method: robonaldo, ablation: none},
          {stage: 3, method: robonaldo, ablation: no_adaptive_sampling}]
  controller: heuristic   # the paper evaluates its Stage-3 policies with the heuristic planner
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 4.5, success_10: 12.6, shot_error: 3.398, peak_speed: 12.084, contact: 28.9, alive: 32.8, success_05_std: 0.2, success_10_std: 0.3, shot_error_std: 0.011, peak_speed_std: 0.064, contact_std: 0.2, alive_std: 2.0}
