# RoboNaldo's low-level learner: rsl-rl PPO with the paper's settings (appendix "PPO (RSL-RL)").
name: robonaldo
use_reference: true
ppo:
  clip_param: 0.2
  entropy_coef: 0.001
  value_loss_coef: 1.0
  use_clipped_value_loss: true
  num_learning_epochs: 5
  num_mini_batches: 4
  num_steps_per_env: 24
  learning_rate: 2.0e-5
  schedule: adaptive
  desired_kl: 0.01
  gamma: 0.99
  lam: 0.95
  max_grad_norm: 1.0
  actor_hidden_dims: [512, 256, 128]
  critic_hidden_dims: [512, 256, 128]
  activation: elu
  obs_normalization: true
  init_noise_std: 1.0
  # The action-noise std a run initialised from its parent stage (init_from) starts at; null keeps the parent's.
  # The paper is silent (its 1.0 is Stage 1's start); the official code's README resumes Stages 2-3 with a small
  # --noise_std. Applied after the parent's weights are loaded; a resumed run (resume=true) keeps its own.
  init_from_noise_std: null
