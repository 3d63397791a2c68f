# Domain randomization (paper appendix "Domain randomization"), event terms of robonaldo/task/events.py.
# reset: drawn per episode, as the paper says (the official code draws the material and CoM once at startup).
reset:
  # MuJoCo has one sliding coefficient per contact: it takes the dynamic draw, kept <= the static one as PhysX's
  # consistent materials do. Restitution maps to the contact's damping ratio (no restitution in MuJoCo).
  randomize_robot_contact: {params: {static_friction: [0.3, 1.6], dynamic_friction: [0.3, 1.2], restitution: [0.0, 0.5]}}
  randomize_torso_com: {params: {offset: [0.025, 0.05, 0.05]}}        # m, +- fore-aft, lateral, vertical
  randomize_joint_default_offset: {params: {bound: 0.01}}              # rad, +- (an encoder bias)
  randomize_actuator_delay: {params: {steps: [0, 2]}}                  # control steps; paper: "a few control steps"
interval:
  push_robot: {params: {interval_s: [1.0, 3.0], lin_vel: [0.5, 0.5, 0.2], ang_vel: [0.52, 0.52, 0.78]}}
