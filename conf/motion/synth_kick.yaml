# The project's own right-foot kick, synthesized offline by IK (robonaldo motion synth), shipped as package data.
name: synth_kick
file: null                 # null: the packaged motion of this name
sampling: adaptive         # adaptive | uniform | start
# Episodes last env.episode_length_s (10 s) whatever the clip's length; after the last frame the reference holds
# it (hold). BeyondMimic resamples a new start frame and teleports the robot; the official RoboNaldo code resets
# the clock at frame 612.
after_last_frame: hold
# BeyondMimic failure-binned adaptive sampling (beyondmimic-in-mjlab section 3.4).
adaptive_kernel_size: 1    # the paper is silent: BeyondMimic's 1 (the official RoboNaldo code uses 3, [1, 0.8, 0.64])
adaptive_lambda: 0.8
adaptive_uniform_ratio: 0.1
adaptive_alpha: 0.001
