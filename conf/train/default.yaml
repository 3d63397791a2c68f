# The paper's scale (appendix "PPO"): up to 1e5 iterations per stage, a checkpoint every 1e3.
max_iterations: 100000
save_interval: 1000
experiment: robonaldo         # project name of the logger; runs of another name are never chained
runs_root: outputs/train      # where training runs live (hydra.run.dir of `train`); run ids are relative to it
# shipped checkpoints, committed to the repository: checkpoint=models:stage1 (`robonaldo models list`). A relative
# path is looked up from the working directory, then from the checkout the package runs from.
models_root: models
# the paper's scale (appendix "PPO"), whatever max_iterations and method.ppo say: rows trained below it are marked
paper_iterations: 100000
paper_steps_per_env: 24
# torch threads of the PPO update and the policy's inference on the CPU (0: auto, as sim.nthread); the environment step
# runs with sim.torch_threads. On the 2-core machine, 256 worlds: the update takes 0.97 s with 2 threads vs 2.09 s
# with 1 (robonaldo bench), while 2 threads on the tiny per-step ops of the env cost milliseconds per op as
# soon as another process loads a core.
update_threads: 0
# torch.distributed backend under torchrun (multi-GPU, README): auto is nccl on cuda and gloo on the CPU.
dist_backend: auto
