# Paper Table "Simulation results and ablations", "HDMI-style reward" (ablation=hdmi_reward): RoboNaldo's reward
# with HDMI's position-force product (Weng et al. 2025; baselines.md section 3) in place of the instant interaction
# reward robot_ball_contact, at its weight slot (2.0, reward/default.yaml). HDMI's defaults: sigma_p 0.3 m,
# sigma_f 40 N, F_th 10 N, gain 5, tol 0. Not given for kicking: the contact window c(t), +-3 reference frames
# around the motion's strike frame ("a few frames" around the impact), and the foot offset (0.05, 0, 0) m in the
# ankle frame (HDMI's foot example).
defaults:
  - default
  - _self_
name: hdmi
task:
  robot_ball_contact: null
  eef_contact_exp:
    weight: 2.0
    params: {sigma_p: 0.3, sigma_f: 40.0, f_thresh: 10.0, gain: 5.0, tol: 0.0, window: 3, offset: [0.05, 0.0, 0.0]}
