# @package _global_
# Paper Table "Simulation results and ablations", row 16: W/o stabilization
defaults:
  - override /regime: moving
experiment:
  row: no_stabilization
  label: "W/o stabilization"
  section: ablation_mechanism
  regime: moving
  method: robonaldo
  ablation: no_stabilization
  chain: ["stage=1", "stage=2", "stage=3 ablation=no_stabilization"]
  implemented: false
  missing_reason: "stage 3 is not implemented yet"
  paper: {success_05: 15.3, success_10: 25.6, shot_error: 3.107, peak_speed: 12.967, contact: 34.1, alive: 24.4, success_05_std: 0.2, success_10_std: 0.3, shot_error_std: 0.036, peak_speed_std: 0.023, contact_std: 1.0, alive_std: 1.2}
