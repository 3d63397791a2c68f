# @package _global_
# A CPU preset for long Stage-1 trainings in pieces (issue 22), measured to learn faster than the paper's settings
# side by side from the same checkpoint on the 2-core CPU (docs/training_log.md, piece 10):
#   robonaldo train stage=1 train=cpu_long env.num_envs=256 resume=true checkpoint=models:stage1
# (256 worlds, the run's scale rather than what it learns, beat 64 and 1,024 per hour and per env step in pieces
# 1-2; scale=cpu sets the worlds after this file, so give them on the command line.)
# A piece trained with it records its one value other than conf/'s in its checkpoints' lineage, and `robonaldo
# report` names it under the row.
defaults:
  - default@train
  - _self_
motion:
  # conf/: adaptive, BeyondMimic's failure-binned start frames, which the paper's Stage 1 follows. At 0.7 % of the
  # paper's env steps the adaptive sampler put 44 % of the starts in the bin of frames 235-282 (uniform: 7.7 %), so
  # the approach from frame 0 was rarely trained from its start. Uniform start frames, from models:stage1 at
  # iteration 11,767, one seed, 1,100 iterations on one core each: on 1,024 free kicks from frame 0, alive 42.5 %
  # against the paper's settings' 28.5 %, contact 5.3 % against 3.2 %.
  sampling: uniform
