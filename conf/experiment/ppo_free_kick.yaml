# @package _global_
# Paper Table "Simulation results and ablations", row 1: PPO
defaults:
  - override /regime: free_kick
experiment:
  row: ppo_free_kick
  label: "PPO"
  section: main_free_kick
  regime: free_kick
  method: ppo
  ablation: none
  chain: ["ppo from scratch, budget of stages 1+2"]
  implemented: false
  missing_reason: "method ppo (pure PPO without the reference) is not implemented yet"
  paper: {success_05: 0.0, success_10: 0.0, shot_error: 4.721, peak_speed: 0.78, contact: 0.0, alive: 0.0, success_05_std: 0.0, success_10_std: 0.0, shot_error_std: 0.007, peak_speed_std: 0.003, contact_std: 0.0, alive_std: 0.0}
