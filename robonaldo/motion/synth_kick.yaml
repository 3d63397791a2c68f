# The project's own right-foot kick, synthesized by IK on the project's G1 (robonaldo motion synth).
# Read by robonaldo/motion/synth.py. The timing follows the official RoboNaldo kick
# (official-robonaldo-code.md section 8: 612 frames at 50 Hz, stand, run-up, left plant, strike at
# 5.30 s with a 6.72 m/s right-ankle peak, follow-through, recovery steps, stand).
#
# Units: s, m, rad, m/s. World frame = the robot's start frame: the pelvis starts over the origin facing +x
# in the knees-bent default pose (conf/robot/g1.yaml) with the soles on the floor; the ball the plan aims at
# is the nominal one (conf/scene/soccer.yaml ball_nominal (1.0, -0.2, 0.115)); "ball +" offsets are from its
# centre. The sole sweeps through that centre; the motion file records its own ball_nominal after the IK: the
# ball on the floor that the sole touches at the strike frame (checks.strike_ball_position), 0.14 m further
# along +x. The IK keeps every joint inside the soft ranges (robot.soft_joint_limit_factor).
# Foot positions are the ankle-roll-link origin, which sits 0.035 m above the floor when the foot is flat.

num_frames: 612              # 12.22 s at 50 Hz, as the official clip

# Run-up: the CoM is carried over the stance foot for every single-support phase (quasi-static gait), so
# each step is: shift the CoM onto the stance foot (double support), then swing.
run_up:
  start_s: 0.90              # standing until here (official: stands ~0-3.6 s, run-up ~3.7-5.2 s; this gait
                             # is slower, it stops the CoM sideways over each stance foot)
  swing_height: 0.07         # m, sole clearance at mid-swing
  steps:                     # swing foot, lift and touch-down times, landing (ankle x, y); step length = x gain
    - {foot: right, lift_s: 1.30, land_s: 1.72, xy: [0.18, -0.10]}   # 0.18 m
    - {foot: left,  lift_s: 2.22, land_s: 2.64, xy: [0.42, 0.06]}    # 0.42 m stride (0.24 past the right)
    - {foot: right, lift_s: 3.14, land_s: 3.56, xy: [0.66, -0.15]}   # 0.48 m stride
  plant:                     # the last run-up step: the LEFT (support) foot beside the ball
    lift_s: 4.06
    land_s: 4.48             # official plant ~5.1-5.2 s (dynamic); here 0.7 s early so the CoM can move over it
    ball_offset: [-0.10, 0.20]   # ankle = ball + this: 0.20 m left of the ball, the sole centre 6 cm behind it
                                 # (official: 0.23 m left, ankle 2-4 cm behind)

kick:                        # the right foot: lift, backswing, strike through the ball centre, follow-through
  side: right                # the kicking foot (robot.feet_bodies [left, right]; must be robot.kick_foot); the
                             # plant and recovery steps are the other foot's; every offset here is for a right kick
  lift_s: 4.92               # the right foot leaves the floor (CoM over the left foot by then)
  backswing_offset: [-0.40, -0.01, 0.30]   # ankle at the backswing apex = ball + this (heel up behind, the
                                           # ankle 0.415 m high); reached at 5.156 s (derived, see strike_speed)
  backswing_pitch: 1.30      # rad, foot pitch at the apex (toe down, sole facing back)
  strike_s: 5.30             # strike time (official 5.30 s, frame 265)
  strike_offset: [-0.06, 0.0, 0.0]         # ankle at the strike = ball + this; the sole passes the ball centre
  strike_pitch: 0.45         # rad, toe down so the sole stays above the floor while sweeping through the ball
  strike_speed: 6.8          # m/s, ankle speed at the strike (official peak 6.72 m/s); the speed rises and
                             # falls as a smoothstep along the swing path, so it peaks at the strike and the
                             # swing lasts 2 * arc length / strike_speed either side (0.49 m: 0.144 s before,
                             # 0.73 m: 0.216 s after)
  follow_offset: [0.42, 0.02, 0.48]        # ankle at the follow-through apex = ball + this, at 5.516 s (official
                                           # lifts the ankle to 0.72 m; here 0.60 m)
  follow_pitch: -0.40        # rad, toe up at the apex
  bezier_pull: 0.45          # swing-path shape: the arcs leave the apexes vertically and cross the strike
                             # point horizontally; control points at this fraction of the apex-strike offsets
  land_s: 6.10               # the right foot is back on the floor, in front of the plant foot
  land_xy: [1.20, -0.17]     # ankle (first recovery step)

recovery:                    # the left foot steps up beside the right one, then the robot stands
  lift_s: 6.75
  land_s: 7.25
  xy: [1.20, 0.067]          # parallel stance at the default width (0.237 m)
  settle_s: 8.00             # CoM back between the feet; stand from here to the end (official stands from ~9.2 s)

com:                         # CoM ground-projection targets, relative to the stance foot's ankle
  rear_x: 0.00               # at the start of single support (sole spans -0.064 .. 0.142 m in x)
  front_x: 0.06              # at its end (the CoM drifts forward over the foot while the other one swings)
  kick_x: 0.04               # during the kick (over the plant foot's sole centre)
  inset_y: 0.012             # towards the swing foot (the sole's capsule endpoints span 0.053 m: ~1.5 cm margin)

arms:                        # posture offsets from the default pose during the kick (balance and look)
  in_s: [4.70, 5.10]         # blend in
  out_s: [5.60, 6.60]        # blend out
  offsets:
    left_shoulder_roll_joint: 0.45       # left arm out to the side
    left_shoulder_pitch_joint: -0.25     # and forward
    right_shoulder_pitch_joint: 0.45     # right arm back, against the kicking leg
    right_shoulder_roll_joint: -0.20

pelvis:
  height_drop: 0.03          # m, pelvis lower than standing (0.757 m) from the first lift to the last landing

seed_jitter:                 # robonaldo motion synth --seed N (N != 0): uniform perturbations for variants
  footstep_xy: 0.02          # m, each run-up landing spot (not the plant)
  strike_speed: 0.3          # m/s

ik:                          # mink differential IK, one solve per sub-step, warm-started from the last frame
  iterations: 4              # sub-steps per 50 Hz frame (the velocity limit is split across them)
  velocity_limit_scale: 0.9  # of the motor limits (scene/g1.yaml: 20-37 rad/s)
  limit_margin: 0.01         # rad, kept inside every soft joint range (midpoint +- robot.soft_joint_limit_factor
                             # x half-range: the ranges of the joint-limit reward)
  damping: 1.0e-3            # Levenberg-Marquardt damping of the QP
  foot_position_cost: 200.0
  foot_orientation_cost: 20.0
  kick_foot_orientation_cost: 2.0   # from the backswing to the follow-through apex (blended in and out):
                                    # the kick foot's pitch is a preference there, its position is not
  com_cost: 100.0            # x, y only: the CoM follows the support targets
  pelvis_height_cost: 20.0
  pelvis_orientation_cost: 5.0
  torso_orientation_cost: 2.0
  posture_cost:              # per joint group (the posture pulls to the default pose + arm offsets): the arms and
    legs: 0.1                #   waist are held firmly so the CoM is moved by the pelvis, not by flailing arms
    waist: 10.0
    arms: 10.0
  settle_iterations: 200     # solves on the first frame (no velocity limit): the default pose, soles flat
