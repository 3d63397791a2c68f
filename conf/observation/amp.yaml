# The AMP baseline's observation (baselines.md 4.1): the policy sees no reference (no_reference's actor and critic
# terms), and the "amp" group is Phi(s) for the G1: joints (29 + 29), root velocities in the root frame (3 + 3), root
# tilt (3), root height (1), ankle and wrist positions in the heading frame (12): 80 dims per state, functions of
# robonaldo/task/phi.py in this order.
defaults:
  - no_reference
  - _self_
name: amp
amp:
  features: [joint_pos, joint_vel, base_lin_vel_b, base_ang_vel_b, projected_gravity, root_height, key_body_pos_h]
  key_bodies: [left_ankle_roll_link, right_ankle_roll_link, left_wrist_yaw_link, right_wrist_yaw_link]
