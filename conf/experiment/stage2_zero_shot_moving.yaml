# @package _global_
# Paper Table "Simulation results and ablations", row 10: Stage~2 zero-shot
defaults:
  - override /regime: moving
experiment:
  row: stage2_zero_shot_moving
  label: "Stage~2 zero-shot"
  section: main_moving
  regime: moving
  method: robonaldo
  ablation: none
  chain: ["stage=1", "stage=2"]
  implemented: true
  missing_reason: ""
  paper: {success_05: 1.9, success_10: 7.2, shot_error: 3.159, peak_speed: 4.25, contact: 15.3, alive: 37.4, success_05_std: 0.1, success_10_std: 0.1, shot_error_std: 0.003, peak_speed_std: 0.009, contact_std: 0.4, alive_std: 0.2}
