# @package _global_
# Paper Table "Simulation results and ablations", PAiD rows (Kong et al. 2026), re-implemented in this environment
# as baselines.md section 2.4 recommends: Stage I tracking (stage=1), then Stage II with PAiD's observations and
# rewards (stage=2 free kick; stage=3 for the moving-ball row, from Stage I: RoboNaldo's incoming-ball
# distribution), with PAiD's recurrent policy and PPO settings (section 2.3). No Stage-3 interface. Deviations:
# flat ground (no +-2 cm heightfield), the stage's ball ranges instead of PAiD's arc/radius placement, the
# project's DR in place of the unreleased Stage III.
defaults:
  - /method/robonaldo@method
  - override /observation: paid
  - override /reward: paid
  - _self_
method:
  name: paid
  use_reference: true
  reward_weights: table
  removes: [planner]
  groups: {observation: paid, reward: paid}
  ppo:
    clip_param: 0.2
    entropy_coef: 0.005
    num_learning_epochs: 5
    num_mini_batches: 4
    num_steps_per_env: 24
    learning_rate: 1.0e-3
    schedule: adaptive
    desired_kl: 0.01
    gamma: 0.99
    lam: 0.95
    max_grad_norm: 1.0
    actor_hidden_dims: [128, 64, 32]
    critic_hidden_dims: [128, 64, 32]
    obs_normalization: true
    rnn: {type: lstm, hidden_dim: 128, num_layers: 2}
