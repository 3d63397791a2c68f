# Moving-ball regime (paper "Setup and metrics"): a ball launched at 0-5 m/s toward a random point
# in a 2 m x 2 m frontal square around the nominal ball.
name: moving
ball_square: 2.0
ball_speed: [0.0, 5.0]
