# MuJoCo C engine batched over worlds with mujoco.rollout (CPU default).
# Timing from the paper (appendix "Simulation"): 5 ms physics, decimation 4 (50 Hz control).
# Solver settings as in mjlab's G1 tracking task (the paper used PhysX, 8/4 iterations).
backend: cpu
timestep: 0.005
decimation: 4
nthread: 0                # rollout threads; 0: auto, the cores free at start / the launcher's parallel jobs (robonaldo.core.threads)
# torch intra-op threads of the environment step on the CPU (0: auto, as nthread). 1: the
# per-step ops are small, and a second thread makes each one wait milliseconds for a core once another process
# loads the machine (bench.scaling; the PPO update and inference have train.update_threads).
torch_threads: 1
integrator: implicitfast
cone: pyramidal
solver: newton
iterations: 10
ls_iterations: 20
tolerance: 1.0e-8
ls_tolerance: 0.01
warp: null                # sim.backend=warp's settings (conf/sim/warp.yaml)
