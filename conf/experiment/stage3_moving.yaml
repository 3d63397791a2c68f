# @package _global_
# Paper Table "Simulation results and ablations", row 11: \method{} stage~3
defaults:
  - override /regime: moving
experiment:
  row: stage3_moving
  label: "\\method{} stage~3"
  section: main_moving
  regime: moving
  method: robonaldo
  ablation: none
  chain: ["stage=1", "stage=2", "stage=3"]
  implemented: false
  missing_reason: "stage 3 is not implemented yet"
  paper: {success_05: 32.4, success_10: 63.3, shot_error: 1.131, peak_speed: 13.875, contact: 79.2, alive: 98.8, success_05_std: 0.6, success_10_std: 0.6, shot_error_std: 0.004, peak_speed_std: 0.004, contact_std: 0.1, alive_std: 0.1}
