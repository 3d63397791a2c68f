# The project's own right-foot kick, synthesized offline by IK (robonaldo motion synth), shipped as package data.
name: synth_kick
file: null                 # null: the packaged motion of this name
sampling: adaptive         # adaptive | uniform | start
# BeyondMimic failure-binned adaptive sampling (beyondmimic-in-mjlab section 3.4).
adaptive_kernel_size: 1
adaptive_lambda: 0.8
adaptive_uniform_ratio: 0.1
adaptive_alpha: 0.001
