# @package _global_
# Paper Table "Simulation results and ablations", AMP rows: adversarial motion priors (Peng et al. 2021;
# baselines.md sections 4.1 and 5b) on RoboNaldo's environment: the task and regularisation rewards (the stage's
# w_task, w_reg) mixed with a style reward from a discriminator on transitions of the same reference kick; no
# tracking reward and no reference input, from the default pose and a random policy (`stage.init_from_stage=null`),
# RoboNaldo's PPO settings. No Stage-3 interface.
# Terminations: the stage's (termination/default: anchor and end-effector height against the reference, anchor
# orientation), although this method never observes the reference. A policy that does not follow the kick is ended
# as the reference's right ankle rises (0.56 m at frames 272-283); the paper's PPO row (alive 0.0 %) suggests it did
# the same. Evaluation's alive is this rule too (the row files' experiment.alive: terminations; `fall` evaluates with
# eval.fall_terminations instead): not ended by a termination before the time-out.
defaults:
  - /method/robonaldo@method
  - override /observation: amp
  - override /events: default_pose
  - _self_
method:
  name: amp
  use_reference: false
  removes: [planner]
  groups: {observation: amp, events: default_pose}
  amp:
    # Phi(s): the observation table's amp group (conf/observation/amp.yaml)
    task_weight: 0.5          # w_G (Peng et al.: w_G = w_S = 0.5)
    style_weight: 0.5         # w_S
    grad_penalty: 10.0        # w_gp, on reference samples
    hidden_dims: [1024, 512]  # ReLU
    learning_rate: 1.0e-4     # the discriminator's own Adam
    weight_decay: 1.0e-4
    replay_size: 1000000      # policy transitions
    obs_normalization: true
