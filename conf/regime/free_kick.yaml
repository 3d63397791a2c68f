# Free-kick evaluation regime (paper "Setup and metrics"): a stationary ball sampled in a
# 1 m x 1 m frontal square around the nominal ball. Episodes start at the reference's first frame.
name: free_kick
events:
  start_frame: {fn: fixed_start_frame, params: {frame: 0}}
  ball: {fn: regime_ball, params: {half_width: 0.5, speed: [0.0, 0.0], incoming_half_angle_deg: 0.0, arrival_jitter_s: 0.0}}
# Evaluation episodes: the kick entered at tau_kick exactly, one round per episode, each episode recorded.
episodes: {kick_entry_jitter: false, goal_round_reset: false, episode_records: true}
