#!/usr/bin/env bash
# The next piece of a shipped model's training on one NVIDIA GPU, in a fixed wall-clock budget: for a session that
# is lent a GPU for minutes (the device tool brings back at most 8 files, 2 folders down).
#   bash benchmarks/gpu_piece.sh OUT [MINUTES] [MODEL] [extra Hydra overrides ...]
# Resumes checkpoint=models:MODEL (default stage1) at the paper's 4096 worlds with sim=warp device=cuda
# (DEVICE_ARGS, WORLDS override these), stops it with SIGINT after MINUTES (default 4; the trainer checkpoints on
# it), and copies the newest checkpoint, its hash, progress.jsonl and run.json flat into OUT/piece (the run stays in
# RUNS_ROOT, default a temporary folder, so that OUT holds nothing else). The piece records its machine and GPU.
# Back on the CPU machine, evaluate it and ship it as the model's next piece:
#   robonaldo eval checkpoint=OUT/piece/model_N.pt experiment=stage1_free_kick eval.episodes=1024
#   robonaldo models ship OUT/piece/model_N.pt --name stage1 --eval <that eval's run dir>
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:?usage: bash benchmarks/gpu_piece.sh OUT [MINUTES] [MODEL] [overrides ...]}
MINUTES=${2:-4}
MODEL=${3:-stage1}
shift $(($# < 3 ? $# : 3))
read -r -a DEVICE <<< "${DEVICE_ARGS:-sim=warp device=cuda}"
WORLDS=${WORLDS:-4096}
MANIFEST=models/$MODEL/model.json
[ -f "$MANIFEST" ] || { echo "gpu_piece: no shipped model $MODEL ($MANIFEST); shipped: $(ls models)" >&2; exit 2; }
STAGE=$(python -c "import json, sys; print(json.load(open(sys.argv[1]))['stage'])" "$MANIFEST")
SECONDS_BUDGET=$(python -c "import sys; print(max(1, int(float(sys.argv[1]) * 60)))" "$MINUTES")
# the run itself lives outside OUT (its periodic checkpoints and logs would crowd out the files that come back)
RUNS=${RUNS_ROOT:-$(mktemp -d)}
RUN=$RUNS/gpu_piece
mkdir -p "$OUT/piece"
rc=0
# SIGINT at the budget: the trainer saves a checkpoint and exits 130 (timeout then returns 124)
timeout -s INT -k 300 "$SECONDS_BUDGET" robonaldo train "stage=$STAGE" resume=true "checkpoint=models:$MODEL" \
  "env.num_envs=$WORLDS" "${DEVICE[@]}" train.save_interval=50 "train.runs_root=$RUNS" "hydra.run.dir=$RUN" \
  "$@" > "$OUT/piece/train.log" 2>&1 || rc=$?
if [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ] && [ "$rc" -ne 130 ]; then
  tail -30 "$OUT/piece/train.log"; exit "$rc"
fi
CKPT=$(ls -v "$RUN"/model_*.pt 2>/dev/null | tail -1)
[ -n "$CKPT" ] || { tail -30 "$OUT/piece/train.log"; echo "gpu_piece: the run saved no checkpoint" >&2; exit 1; }
cp "$CKPT" "$CKPT.sha256" "$RUN/progress.jsonl" "$RUN/run.json" "$OUT/piece/"
grep -E "^it [0-9]+/" "$OUT/piece/train.log" | tail -3
echo "gpu_piece: $OUT/piece/$(basename "$CKPT") (resumed models:$MODEL, $WORLDS worlds, ${MINUTES} min)"
