# @package _global_
# Paper Table "Simulation results and ablations", row 17: HDMI-style reward
defaults:
  - override /regime: free_kick
# Budget: S1 (robonaldo): train.max_iterations; S2 (robonaldo, hdmi_reward): train.max_iterations.
experiment:
  row: hdmi_reward
  order: 17
  label: "HDMI-style reward"
  section: ablation_interaction
  regime: free_kick
  chain: [{stage: 1, method: robonaldo, ablation: none}, {stage: 2, method: robonaldo, ablation: hdmi_reward}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 2.5, success_10: 8.9, shot_error: 2.865, peak_speed: 2.715, contact: 45.0, alive: 98.7, success_05_std: 0.1, success_10_std: 0.2, shot_error_std: 0.001, peak_speed_std: 0.012, contact_std: 0.4, alive_std: 0.2}
