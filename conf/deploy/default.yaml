# Deployment: robonaldo export (ONNX) and robonaldo sim2sim (the deploy loop in MuJoCo and the hardware protocol).
# Paper appendix "Deployment Details"; where it is silent, the official deploy stack (official-robonaldo-code.md
# section 10, unverified origin); where both are silent, ours (marked).
control_hz: 50.0              # paper: the control loop runs at 50 Hz
warmup_steps: 10              # paper: q_target = (1 - t/10) q0 + (t/10) a_1, t = 1..10
zero_fill_history: true       # paper: the five-step history buffers are zero-filled on entry
odometry: true                # ours: the anchor cue uses the simulated base position (false: held at the entry pose)
joint_order: null             # sim2sim: require this order of the ONNX file (mujoco | isaaclab); null: the file's
# The observation terms whose values are per joint (29, in joint order): permuted per history slot for the
# isaaclab order, with the action output (paper "Joint-index remapping").
per_joint_terms: [ref_joint_pos, ref_joint_vel, joint_pos_rel, joint_vel, last_action]
parity_steps: 64              # ours: recorded evaluation steps whose observations the parity check runs
parity_tolerance: 1.0e-5      # ours: max |onnxruntime - torch| of the exported actions
perception:
  enabled: true
  rate_hz: 10.0               # paper: ~10 Hz point clouds
  noise_m: 0.03               # ours (paper silent): the training ball-observation noise bound (official, s. 3)
  dropout: 0.1                # ours (paper silent): a tenth of the measurements lost
  stale_s: 0.3                # paper: detections older than 300 ms are flagged invalid
  target_noise_m: 0.05        # ours (paper silent): AprilTag target measurement std
kalman:                       # official deploy fuser (3-D constant velocity)
  process_pos: 0.01           # Q = diag(0.01 x 3, 0.3 x 3), here per second of prediction
  process_vel: 0.3
  measurement: 0.02           # R = 0.02 I
  initial: 0.5                # P0 = 0.5 I
  gate_m: 0.8                 # jump gate: re-initialise
  dt_min: 0.001               # dt clip [1e-3, 0.2] s
  dt_max: 0.2
fsm:
  stand_s: 1.0                # ours: the operator starts the policy after 1 s of stand
  stand_ramp_s: 0.5           # ours: stand blends the measured pose into the default pose
  stand_gain_scale: 10.0      # ours: stand holds the default pose with 10x the policy's gains (the policy's own
                              # gains are too soft to hold a static pose; the official stack's FixedPose has its own)
  damping_kd: 3.0             # ours (paper: "an immediate damping (passive) mode"): joint damping in damping
  damping_tilt_deg: 60.0      # ours: the safety operator presses damping when the pelvis tilts beyond this
moving_gate:                  # official deploy's Score gate (defaults radius 0.5 m, horizon 0.5 s; trigger 13
  hold_frame: 0               # frames = 0.26 s before its strike frame)
  lead_s: 0.26
  radius_m: 0.5
trials:                       # paper Sec. "Experimental Results", Table "Real-world shooting results"
  seed: 0
  per_target: 10              # free-kick trials per target (paper: 58 / 50 / 28)
  targets_y: {left: 1.5, center: 0.0, right: -1.5}   # ours: beyond a sixth of the target width (report's sides)
  kick_distance_m: 3.0        # paper: free kicks from 3 m
  target_z: 0.5               # ours: a low target (paper: "low-target")
  ball_jitter_m: 0.05         # ours: the ball placed by hand at the strike spot
  moving: 10                  # moving-ball trials (paper: 27)
  pass_distance_m: 3.0        # ours: human passes from 3 m
  pass_speed_mps: [1.0, 3.0]  # ours: within the paper's 0-5 m/s simulated moving-ball range
  pass_angle_deg: 30.0        # ours
  moving_target_y: [-1.5, 1.5]   # paper: moving-ball targets are random
  duration_s: 8.0             # ours: strike at ~5.3 s of the reference, then the follow-through
  fall_height_m: 0.4          # ours: alive while the pelvis stays above 0.4 m
  video_trial: 1              # the second free-kick trial (centre target when per_target = 1)
