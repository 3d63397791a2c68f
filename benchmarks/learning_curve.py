"""Evidence that Stage 1 learns: train on CPU for a fixed wall-clock budget, then write the curve of mean
episode length and tracking reward (CSV and PNG) from the run's progress.jsonl.

    python benchmarks/learning_curve.py --minutes 30 --num-envs 256 [-- extra Hydra overrides]

Stops the run with SIGINT at the budget (the trainer checkpoints on it), so the curve and a checkpoint
remain. The run's directory is chosen here (``hydra.run.dir`` under the runs root, so it is a run like any
other in ``robonaldo runs``), not parsed from the trainer's output. Not a CI test.
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--num-envs", type=int, default=256)
    ap.add_argument("--out", type=Path, default=Path("outputs/learning_curve"))
    ap.add_argument("--runs-root", type=Path, default=Path("outputs/train"), help="train.runs_root of the run")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    run_dir = args.runs_root / f"learning_curve-{time.strftime('%Y-%m-%d_%H-%M-%S')}"
    cmd = [sys.executable, "-m", "robonaldo.cli", "train", "stage=1", f"env.num_envs={args.num_envs}",
           "train.max_iterations=1000000", "train.save_interval=50", "logger=tensorboard",
           f"train.runs_root={args.runs_root}", f"hydra.run.dir={run_dir}", *args.overrides]
    log = open(args.out / "train_stdout.log", "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    deadline = time.time() + args.minutes * 60
    while proc.poll() is None and time.time() < deadline:
        time.sleep(5)
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=300)
    if not (run_dir / "progress.jsonl").exists():
        raise SystemExit(f"the run wrote no progress (see {args.out / 'train_stdout.log'}): {run_dir}")
    write_curve(run_dir / "progress.jsonl", args.out, args.num_envs, args.minutes)


def write_curve(progress: Path, out: Path, num_envs: int, minutes: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    rows = [json.loads(l) for l in progress.read_text().splitlines() if l.strip()]
    df = pd.DataFrame(rows).apply(pd.to_numeric)  # null (no episode ended yet) -> NaN
    df.to_csv(out / "learning_curve.csv", index=False)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].plot(df.iteration + 1, df.mean_episode_length)
    ax[0].set(xlabel="PPO iteration", ylabel="mean episode length (steps)", title="Stage 1: episode length")
    ax[1].plot(df.iteration + 1, df.tracking_reward, color="tab:orange")
    ax[1].set(xlabel="PPO iteration", ylabel="tracking reward per second (sum of motion terms)",
              title="Stage 1: tracking reward")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(f"robonaldo train stage=1 on CPU: {num_envs} worlds, {minutes:g} min budget, "
                 f"{len(df)} iterations")
    fig.tight_layout()
    fig.savefig(out / "learning_curve.png", dpi=120)
    first, last = df.head(5).mean(numeric_only=True), df.tail(5).mean(numeric_only=True)
    summary = {"iterations": len(df), "episode_length_first5": first.mean_episode_length,
               "episode_length_last5": last.mean_episode_length, "tracking_first5": first.tracking_reward,
               "tracking_last5": last.tracking_reward, "env_steps_per_s_median": float(df.env_steps_per_s.median())}
    summary = {k: (None if v != v else v) for k, v in summary.items()}  # NaN is not JSON
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False))
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
