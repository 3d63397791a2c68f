# @package _global_
# Paper Table "Simulation results and ablations", row 17: HDMI-style reward
defaults:
  - override /regime: free_kick
experiment:
  row: hdmi_reward
  label: "HDMI-style reward"
  section: ablation_interaction
  regime: free_kick
  method: robonaldo
  ablation: hdmi_reward
  chain: ["stage=1", "stage=2 ablation=hdmi_reward"]
  implemented: false
  missing_reason: "ablation hdmi_reward is not implemented yet"
  paper: {success_05: 2.5, success_10: 8.9, shot_error: 2.865, peak_speed: 2.715, contact: 45.0, alive: 98.7, success_05_std: 0.1, success_10_std: 0.2, shot_error_std: 0.001, peak_speed_std: 0.012, contact_std: 0.4, alive_std: 0.2}
