# @package _global_
# Paper Table "Simulation results and ablations", "HDMI-style reward": Stage 2 trained with HDMI's
# position-force product in place of the instant interaction reward (conf/reward/hdmi.yaml), from the Stage-1 run.
defaults:
  - override /reward: hdmi
  - _self_
ablation:
  name: hdmi_reward
  stages: [2]
  removes: []
  groups: {reward: hdmi}
