# Moving-ball regime (paper "Setup and metrics"): a ball launched at 0-5 m/s toward a random point
# in a 2 m x 2 m frontal square around the nominal ball.
# Not given by the paper: incoming directions within +-60 deg of straight at the robot, and the arrival time of the
# ball at its aim point, 1.1 +- 0.25 s after the episode starts. Stage 1-2 episodes start lead_s = 1.1 s before the
# reference's strike (so the ball arrives at the strike time); a Stage-3 episode starts in locomotion and its
# planner chooses when to kick. The ball travels at most ~6.8 m (the official code releases the ball 0.95-1.2 s
# before it reaches its spot).
name: moving
events:
  start_frame: {fn: frames_before_strike, params: {lead_s: 1.1}}
  ball: {fn: regime_ball, params: {half_width: 1.0, speed: [0.0, 5.0], incoming_half_angle_deg: 60.0, arrival_s: 1.1, arrival_jitter_s: 0.25}}
# Evaluation episodes: the kick entered at tau_kick exactly, one round per episode, each episode recorded.
episodes: {kick_entry_jitter: false, goal_round_reset: false, episode_records: true}
