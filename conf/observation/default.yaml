# Paper appendix Table "Policy observation vector": the actor's terms in this order, 29+29+3+6 + 5x(3+29+29+29)
# + 5x(3+3) = 547; the privileged critic adds noise-free extras, 760 in all. Each key is a function of
# robonaldo/task/observations.py. noise: uniform bound of the actor's noise, drawn once per sample (a history keeps
# its noisy samples); the paper gives none, these are the official code's (its section 3).
name: default
history: 5
actor_dim: 547
critic_dim: 760
actor:
  ref_joint_pos: {}
  ref_joint_vel: {}
  # The anchor cue (3 + 6); in Stage 3 it shows the 9-dim locomotion command instead (the table's dagger): the
  # desired anchor position and heading in the anchor frame.
  anchor_pos_b:  {noise: 0.05}
  anchor_ori_b:  {noise: 0.05}
  base_ang_vel:  {history: true, noise: 0.2}
  joint_pos_rel: {history: true, noise: 0.01}
  joint_vel:     {history: true, noise: 0.5}
  last_action:   {history: true}
  # The paper expresses ball and target "in the robot frame" and deploys them in the pelvis frame (appendix
  # "Perception"); the official training code uses the torso frame for the ball.
  ball_pos_b:    {history: true, noise: 0.03, params: {frame_body: pelvis}}
  target_pos_b:  {history: true, noise: 0.1, params: {frame_body: pelvis}}
critic_extra:
  body_pos_b: {}
  body_ori_b: {}
  body_lin_vel_b: {}
  body_ang_vel_b: {}
  base_lin_vel: {}
