# The official RoboNaldo reference kick (robonaldo motion fetch imports it into the user cache).
name: right_kick
file: null                 # null: the cached motion of this name
sampling: adaptive
adaptive_kernel_size: 1
adaptive_lambda: 0.8
adaptive_uniform_ratio: 0.1
adaptive_alpha: 0.001
