#!/usr/bin/env bash
# One-GPU check of the MuJoCo Warp backend, one command, at most 8 minutes on one NVIDIA GPU:
#   bash benchmarks/gpu_check.sh [OUT]        (default OUT: outputs/gpu_check)
# 1. robonaldo bench at 4096 worlds (sim=warp device=cuda): every bench row (raw rollout on the CPU, backend step,
#    physics_only = mjw.step in a CUDA graph, env step, PPO iteration = train-inclusive) and the GPU memory;
# 2. a 4-minute Stage-1 learning curve at 4096 worlds (benchmarks/learning_curve.py): episode length and tracking
#    against wall time, PNG + CSV;
# 3. one table of both, with the goals for an H100: env_step >= 60% of physics_only, train-inclusive >= 160k env
#    steps/s. Written by construction on a machine without a GPU: not measured on a GPU yet.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-outputs/gpu_check}
WORLDS=${WORLDS:-4096}
mkdir -p "$OUT"
python - <<'PY'
import importlib.util, sys, torch
if not torch.cuda.is_available():
    sys.exit("gpu_check: torch sees no CUDA GPU (a CUDA build of torch and an NVIDIA driver are needed; README: PyTorch)")
if importlib.util.find_spec("mujoco_warp") is None:
    sys.exit("gpu_check: MuJoCo Warp is not installed: pip install -e '.[gpu]'")
PY
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$OUT/gpu.txt"
# about 2.5 min: Warp's first CUDA compile (cached for step 2), 50 control steps x 3 repeats per row
timeout 240 robonaldo bench sim=warp device=cuda bench.num_envs="$WORLDS" bench.steps=50 bench.repeats=3 \
  hydra.run.dir="$OUT/bench" > "$OUT/bench.log" 2>&1 || { tail -30 "$OUT/bench.log"; exit 1; }
# 4 minutes of training plus start-up and the final checkpoint
timeout 330 python benchmarks/learning_curve.py --minutes 4 --num-envs "$WORLDS" --out "$OUT/curve" \
  --runs-root "$OUT/train" -- sim=warp device=cuda > "$OUT/curve.log" 2>&1 || { tail -30 "$OUT/curve.log"; exit 1; }
python benchmarks/gpu_check_table.py "$OUT"
