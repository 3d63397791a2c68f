# Soccer scene (paper appendix "Simulation", section "Setup and metrics", Table "Three-stage curriculum").
ball_radius: 0.115            # m
ball_mass: 0.41               # kg
# MuJoCo has no restitution coefficient; the bounce comes from the contact spring-damper.
# Direct stiffness/damping (negative solref) on a ball geom with priority gives e ~ 0.95 in a drop test
# at 5 ms (tests/test_scene.py measures it). Paper: restitution 0.95.
ball_solref: [-20000.0, -1.5]
ball_solimp: [0.9, 0.95, 0.001, 0.5, 2.0]
ball_priority: 2
ball_friction: [0.5, 0.005, 0.0001]   # sliding, torsional, rolling
# m, in the robot's start frame: the ball the synthesized kick aims at (robonaldo motion synth). Episodes place
# the ball around each motion's own ball_nominal, recorded in the motion file (the ball that touches the kick
# foot's sole at the strike frame).
ball_nominal: [1.0, -0.2, 0.115]
floor_friction: 1.0
goal_plane_x: 5.0             # m, the goal plane 5 m ahead of the robot's start
target_area: [8.0, 2.0]       # m, width (y) x height (z), centred on y = 0, from z = 0
