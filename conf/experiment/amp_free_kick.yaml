# @package _global_
# Paper Table "Simulation results and ablations", row 2: AMP
defaults:
  - override /regime: free_kick
# Budget: S2 (amp): 2 x train.max_iterations (the 2 stages it replaces).
experiment:
  row: amp_free_kick
  order: 2
  label: "AMP"
  section: main_free_kick
  regime: free_kick
  # AMP from a random policy on the free-kick task, the budget of stages 1+2
  chain: [{stage: 2, method: amp, ablation: none, budget: 2}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 0.9, success_10: 3.3, shot_error: 3.733, peak_speed: 1.771, contact: 38.6, alive: 41.6, success_05_std: 0.1, success_10_std: 0.1, shot_error_std: 0.004, peak_speed_std: 0.051, contact_std: 2.8, alive_std: 2.3}
