# The official RoboNaldo reference kick (robonaldo motion fetch imports it into the user cache).
name: right_kick
file: null                 # null: the cached motion of this name
sampling: adaptive
after_last_frame: hold     # after the last frame the reference holds it (see synth_kick.yaml)
adaptive_kernel_size: 1    # the paper is silent: BeyondMimic's 1 (the official RoboNaldo code uses 3, [1, 0.8, 0.64])
adaptive_lambda: 0.8
adaptive_uniform_ratio: 0.1
adaptive_alpha: 0.001
