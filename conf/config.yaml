# RoboNaldo primary config. Groups hold the paper's numbers; see each file's header for its source.
defaults:
  - base_config
  - stage: "1"
  - reward: default
  - observation: default
  - termination: default
  - events: default
  - dr: default
  - ablation: none
  - controller: heuristic     # Stage 3's high-level controller (heuristic | scripted)
  - method: robonaldo
  - regime: free_kick
  - sim: cpu
  - motion: synth_kick        # the project's own kick, shipped; right_kick after robonaldo motion fetch
  - robot: g1
  - scene: soccer
  - experiment: none
  - deploy: default           # robonaldo export / sim2sim (conf/deploy/default.yaml)
  - train: default            # the paper's 1e5 iterations; train=quick: a bounded CPU run; train=cpu_long, cpu_long_drift: CPU presets
  - scale: cpu                # worlds: cpu (64) | paper (the paper's 4096, for a GPU); recorded in each run's lineage
  - _self_

seed: 0
device: cpu
logger: wandb                 # wandb (offline unless WANDB_MODE is set) | tensorboard | none
checkpoint: null              # eval: a checkpoint path or a run id; train with resume=true: the one to continue
resume: false                 # train: continue a run (the newest of this stage, seed, method, ablation, motion)
init_from: null               # train: the parent, a checkpoint path or a run id (default: stage.init_from_stage)
env:
  # num_envs: set by the scale group (cpu: 64, paper: 4096); env.num_envs=N overrides it
  paper_num_envs: 4096        # paper appendix "Simulation": 4096 parallel environments (the paper's scale)
  mib_per_world: 1.1          # measured resident memory per world (README, bench.memory): more worlds than fit refuse
  episode_length_s: 10.0      # paper appendix "Simulation": 10 s (500 steps)
  max_qvel: 1000.0            # rad/s or m/s: above it (or non-finite) the world is unstable and reset
eval:
  episodes: 16384             # section "Setup and metrics": 16,384 held-out episodes, in batches of one per world
  seed_offset: 1000003        # eval seeds = seed + offset, disjoint from training seeds
  success_thresholds: [0.5, 1.0]
  weak_shot_speed: 3.0        # m/s, failure label "weak shot" (not in the paper)
  direction_delay_steps: 5    # PAiD's ball-direction metric, 5 control steps after contact
  # The terminations of a row's `experiment.alive: fall` (not in the paper, which gives no fall rule): the anchor
  # body (robot.anchor_body) below min_height or tilted past max_tilt_deg from upright. The reference's anchor stays
  # within 0.745-0.808 m and 2.8 deg (synth_kick). They replace the stage's terminations in evaluation only.
  fall_terminations:
    fall_height: {params: {min_height: 0.4}}
    fall_tilt: {params: {max_tilt_deg: 60.0}}
    nonfinite_state: {}
  # Whose terminations end an episode of a row with `experiment.alive: terminations`: checkpoint (those it was
  # trained with) or conf (the stage's in conf/, the paper's, in their place: a policy trained with a termination not
  # in the paper, e.g. train=cpu_long_drift, judged by the paper's). The stage is the checkpoint's unless the command
  # names one (stage=2 judges a Stage-1 policy by Stage 2's). summary.json records the terms used.
  terminations: checkpoint
bench:
  num_envs: 256
  steps: 100                  # control steps per measurement
  repeats: 3                  # measurements; the median is reported
  busy: false                 # also measure the layers with another process spinning on one core
  contend: 0                  # K: each thread policy alone and beside 1..K processes stepping the same env (fair share)
  scaling: false              # env_step over scaling_worlds x rollout threads x torch threads (scaling_threads)
  scaling_worlds: [64, 256, 1024]
  scaling_threads: [1, 2]
  memory: false               # resident memory per world (two fresh processes)
play:                         # robonaldo play: evaluation episodes rendered (or in the viewer)
  video: null                 # out.mp4 (pip install 'robonaldo[video]') or out.gif
  viewer: false
  episodes: 1
  size: [480, 640]            # height, width (pixels)
  camera: [20.0, -20.0, 6.0]  # azimuth (deg, from +x), elevation (deg), distance (m): behind the robot, facing the goal
  trail_steps: 25             # control steps of ball trail
  trail_radius: 0.03          # m
  strip: null                 # out.png: frames of the first episode side by side, each labelled with its step
  strip_steps: []             # which control steps (those past the episode's end are left out); empty: evenly spaced
  strip_count: 6
  # start: play.strip_steps are steps of the episode; contact: offsets from its first ball contact, so one command
  # frames the strike of whichever episode is shown: play.strip_from=contact 'play.strip_steps=[-26,-8,0,8,24]'
  strip_from: start
  worlds: 1                   # episodes run side by side (one per world); batch b is reset with seed + b
  # show only the episodes where all of these hold (alive, contact, success_05, success_10), for example a kick that
  # stays up: 'play.where=[alive,contact]' play.worlds=64. The printout and play.json say how many were tried.
  where: []
  max_tries: 1024             # with play.where: episodes tried before giving up
report:
  launch_speed: 1.0           # m/s, n_valid of the real-world table: contact with this post-contact speed
  heatmap_bins: [8, 4]        # goal-plane bins (y, z) of the target-conditioned heatmaps
  # appendix Figure "Target-conditioned shooting heatmaps": Stage 2 free-kick, Stage 3 free-kick, Stage 3 moving
  heatmap_rows: [stage2_free_kick, stage3_free_kick, stage3_moving]
  # Paper Table "Comparison of different humanoid soccer systems": Point-acc, Speed, Moving, Ego, Out
  related_work:
    STOFT: [false, false, false, false, false]
    Reactive: [false, false, false, true, true]
    Striker: [false, false, false, true, false]
    HumanX: [false, false, true, false, false]
    PAiD: [false, false, true, true, true]
    RoboNaldo (ours): [true, true, true, true, true]
  related_concurrent: [HumanX, PAiD]
  related_ours: RoboNaldo (ours)
  # The paper's rows were trained on the official kick; a row trained on another motion says so (its own footnote)
  paper_motion: right_kick
  # Paper Table "Perception modules" (appendix "Deployment Details"): range, latency (ms), fast ball, onboard; the
  # report adds the simulated perception that sim2sim runs (deploy.perception)
  perception_modules:
    MoCap (Vicon): [room, "<5", true, false]
    RGB (D435 color): [6 m, 30--60, false, true]
    Depth (D435 depth): [3 m, 30--60, null, true]
    LiDAR (MID-360): [40 m, 10--20, true, true]

hydra:
  job:
    chdir: false
  job_logging:
    loggers:
      OpenGL: {level: WARNING}  # PyOpenGL announces at INFO that OpenGL_accelerate is missing
  callbacks:  # an output folder that cannot be written stops the command with one line, before Hydra fails on it
    output_check:
      _target_: robonaldo.cli.hydra_jobs.OutputCheck
  run:
    dir: outputs/${hydra.job.name}/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}  # microseconds: two runs in one second never share a dir
  sweep:  # beside single runs, so a sweep's jobs are runs like any other (outputs/train/<date>/<time>/<job>)
    dir: outputs/${hydra.job.name}/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
    subdir: ${hydra.job.num}
