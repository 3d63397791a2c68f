# @package _global_
# A CPU preset for long Stage-1 (and Stage-2) trainings in pieces (issue 22): train=cpu_long (uniform start frames)
# plus a termination that is not in the paper, the anchor more than 0.5 m from the reference's in the horizontal plane
# (robonaldo/task/terminations.py: anchor_drift):
#   robonaldo train stage=1 train=cpu_long_drift env.num_envs=256 resume=true checkpoint=models:stage1
# Why: the paper's (BeyondMimic's) terminations look at heights only, so a policy that kicks in place, 0.8-1.0 m
# behind the reference at the strike, is never ended for it; at sigma 0.3 m the anchor-position reward has no
# gradient left there. Measured side by side with train=cpu_long from models:stage1 piece 10 (docs/training_log.md,
# piece 11), seed 1, 875 iterations each on one core each, 1,024 free kicks from frame 0 judged by the paper's
# terminations: contact 17.4 % against 3.7 %, touches the ball and stays up 6.6 % against 1.7 %, 0.41 m behind the
# reference at the strike against 0.98 m, but alive 32.7 % against 49.9 %. It trades alive for contact: one seed.
# Piece 13, from piece 12, 2,031 iterations each, the same way: at threshold 0.8 (on the command line,
# termination.anchor_drift.params.threshold=0.8) against train=cpu_long, contact 19.1 % against 6.3 %, touches and
# stays up 11.5 % against 3.2 %, 0.40 m behind at the strike against 0.89 m, alive 42.9 % against 44.5 %. 0.5 and
# 0.8 have not been measured against each other over a full piece (400 iterations: indistinguishable). Piece 14
# continued at 0.8 m (alive 51.1 %, contact 18.8 % at iteration 17,500); piece 15 too, resumed from the mean of
# piece 14's checkpoints (robonaldo models average; alive 66.5 %, contact 20.0 % for the mean of its own five).
# Piece 16 continued at 0.8 m with method.ppo.schedule=fixed method.ppo.learning_rate=5e-6 on the command line
# (half rsl-rl's adaptive floor; measured from piece 15's mean only, not from the start, so not in this preset):
# alive 73.6 %, contact 20.1 % for the mean of its five, against 64.8 % and 21.7 % with the adaptive rate.
# Piece 17 the same (5e-6): 75.3 % and 21.4 %, against 73.1 % and 22.6 % at 2.5e-6.
# Stage 2 too (docs/training_log.md, session 30): from models:stage1_reg, seed 1, 1,000 iterations each on one core
# each, side by side with train=cpu_long, at 0.8 m with method.ppo.schedule=fixed method.ppo.learning_rate=5e-6
# method.ppo.init_from_noise_std=0.3, the mean of 500-1,000 judged by Stage 2's terminations (the paper's) on 1,024
# free kicks: contact 23.7 % against 18.8 %, alive 81.3 % against 83.8 %; its parent, not trained on Stage 2, 23.1 %
# and 78.2 %. Its mean is models:stage2. At 200 iterations with seed 2 too: contact 24.4 % against 18.8 % (seed 1:
# 25.5 % against 20.6 %). At 0.5 m instead (200 iterations, seeds 1 and 2): contact 23.6 and 22.4 %, alive 76.8 and
# 73.4 %, against 0.8 m's 25.5 and 24.4 %, 78.6 and 82.1 %.
# Measured and not faster with it (piece 14): motion.sampling=adaptive motion.adaptive_uniform_ratio=0.5, alive
# 34.6 % against 47.5 %, each the mean of eight checkpoints (16,250-18,000).
# A piece trained with it records both values other than conf/'s in its checkpoints' lineage, and the evaluation of
# such a checkpoint ends episodes by its terminations, this one included (stricter than the paper's), unless
# eval.terminations=conf (the paper's).
defaults:
  - cpu_long@_global_
  - _self_
termination:
  anchor_drift: {params: {threshold: 0.5}}
