# The policy observation of a method without a reference (method.use_reference=false: the PPO and AMP baselines,
# baselines.md section 5a "no reference-motion terms or reference input"): the default table without the
# reference cue (ref_joint_pos, ref_joint_vel and the anchor cue), 547 - (29 + 29 + 3 + 6) = 480 actor dims and
# 760 - 67 = 693 critic dims.
defaults:
  - default
  - _self_
name: no_reference
actor_dim: 480
critic_dim: 693
actor:
  ref_joint_pos: null
  ref_joint_vel: null
  anchor_pos_b: null
  anchor_ori_b: null
