# @package _global_
# Paper Table "Simulation results and ablations", row 7: PPO
defaults:
  - override /regime: moving
# Budget: S3 (ppo): 3 x train.max_iterations (the 3 stages it replaces).
experiment:
  row: ppo_moving
  order: 7
  label: "PPO"
  section: main_moving
  regime: moving
  # pure PPO from a random policy on the moving-ball task, the budget of stages 1+2+3 (baselines.md 5a)
  chain: [{stage: 3, method: ppo, ablation: none, budget: 3}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 0.6, success_10: 2.3, shot_error: 3.962, peak_speed: 4.251, contact: 0.5, alive: 0.0, success_05_std: 0.1, success_10_std: 0.1, shot_error_std: 0.004, peak_speed_std: 0.013, contact_std: 0.1, alive_std: 0.0}
