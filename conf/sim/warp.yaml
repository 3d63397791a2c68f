# MuJoCo Warp (GPU; also Warp's CPU device for tests): `sim=warp device=cuda`. Needs the `gpu` extra.
# The same scene, timing and solver settings as sim=cpu; MuJoCo Warp computes in float32 and raises the solver
# tolerance to at least 1e-6.
defaults:
  - cpu
  - _self_
backend: warp
warp:
  nconmax: null             # contacts per world; null: sized from the scene (physics/mjwarp.scene_buffer_sizes)
  njmax: null               # constraint rows per world; null: sized from the scene
  cuda_graph: true          # capture the decimated step (and the reset's forward pass) as CUDA graphs on cuda
  overflow_check_steps: 100 # control steps between the (one host read) checks of the buffer overflow counts
