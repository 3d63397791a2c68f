# @package _global_
# Paper Table "Simulation results and ablations", row 1: PPO
defaults:
  - override /regime: free_kick
# Budget: S2 (ppo): 2 x train.max_iterations (the 2 stages it replaces).
experiment:
  row: ppo_free_kick
  order: 1
  label: "PPO"
  section: main_free_kick
  regime: free_kick
  # pure PPO from a random policy on the free-kick task, the budget of stages 1+2
  chain: [{stage: 2, method: ppo, ablation: none, budget: 2}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 0.0, success_10: 0.0, shot_error: 4.721, peak_speed: 0.78, contact: 0.0, alive: 0.0, success_05_std: 0.0, success_10_std: 0.0, shot_error_std: 0.007, peak_speed_std: 0.003, contact_std: 0.0, alive_std: 0.0}
