# Free-kick evaluation regime (paper "Setup and metrics"): a stationary ball sampled in a
# 1 m x 1 m frontal square around the nominal ball.
name: free_kick
ball_square: 1.0          # m, side of the square the ball is sampled in
ball_speed: [0.0, 0.0]    # m/s
