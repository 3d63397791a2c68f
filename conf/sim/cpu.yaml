# MuJoCo C engine batched over worlds with mujoco.rollout (CPU default).
# Timing from the paper (appendix "Simulation"): 5 ms physics, decimation 4 (50 Hz control).
# Solver settings as in mjlab's G1 tracking task (the paper used PhysX, 8/4 iterations).
backend: cpu
timestep: 0.005
decimation: 4
nthread: 0                # rollout threads; 0: one per core
# torch intra-op threads on the CPU path; 0: one per core. robonaldo bench on the 2-core machine, 256 worlds: a
# PPO iteration takes 2.19 s with 2 threads vs 3.50 s with 1 (the update runs while the rollout pool idles);
# the env step alone is the same within noise (bench.scaling).
torch_threads: 0
integrator: implicitfast
cone: pyramidal
solver: newton
iterations: 10
ls_iterations: 20
tolerance: 1.0e-8
ls_tolerance: 0.01
