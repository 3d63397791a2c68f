# Domain randomization (paper appendix "Domain randomization"), sampled per episode.
enabled: true
static_friction: [0.3, 1.6]
dynamic_friction: [0.3, 1.2]   # MuJoCo has one sliding coefficient; see robonaldo/events.py
restitution: [0.0, 0.5]
joint_default_offset: 0.01     # rad, +-
torso_com_offset: [0.025, 0.05, 0.05]   # m, +- fore-aft, lateral, vertical
actuator_delay_steps: [0, 2]   # control steps; paper: "a few control steps"
push_interval_s: [1.0, 3.0]
push_lin_vel: [0.5, 0.5, 0.2]      # m/s, +- x, y, z
push_ang_vel: [0.52, 0.52, 0.78]   # rad/s, +- roll, pitch, yaw
