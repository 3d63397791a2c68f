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

from robonaldo.core import jsonio


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--num-envs", type=int, default=256)
    ap.add_argument("--out", type=Path, default=Path("outputs/learning_curve"))
    ap.add_argument("--runs-root", type=Path, default=Path("outputs/train"), help="train.runs_root of the run")
    ap.add_argument("--baseline", type=Path, default=BASELINE, help="an earlier curve's CSV, plotted beside")
    ap.add_argument("--baseline-label", default="before the audit fixes", help="the earlier curve's legend")
    ap.add_argument("--eval-episodes", type=int, default=0, help="then evaluate the final checkpoint (free kick)")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    run_dir = args.runs_root / f"learning_curve-{time.strftime('%Y-%m-%d_%H-%M-%S')}"
    cmd = [sys.executable, "-m", "robonaldo.cli.commands", "train", "stage=1", f"env.num_envs={args.num_envs}",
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
    summary = write_curve(run_dir / "progress.jsonl", args.out, args.num_envs, args.minutes, args.baseline,
                          baseline_label=args.baseline_label)
    if args.eval_episodes:
        summary["eval"] = evaluate(run_dir, args.out, args.eval_episodes, args.num_envs, args.overrides)
        (args.out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False))


def evaluate(run_dir: Path, out: Path, episodes: int, num_envs: int, overrides: list[str]) -> dict:
    """``robonaldo eval`` of the run's newest checkpoint in the free-kick regime; its summary.json."""
    ckpt = max(run_dir.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
    eval_dir = out / "eval"
    cmd = [sys.executable, "-m", "robonaldo.cli.commands", "eval", f"checkpoint={ckpt}", "regime=free_kick",
           f"eval.episodes={episodes}", f"env.num_envs={min(num_envs, episodes)}", f"hydra.run.dir={eval_dir}",
           *[o for o in overrides if o.startswith(("sim.", "method.ppo."))]]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"eval failed:\n{r.stdout[-2000:]}{r.stderr[-2000:]}")
    result = json.loads((eval_dir / "summary.json").read_text())
    print(json.dumps({k: result.get(k) for k in ("episodes", "alive", "contact", "shot_error")}, indent=1))
    return result


BASELINE = Path(__file__).resolve().parents[1] / "docs" / "learning_curve_stage1_cpu.csv"
BASELINE_STEPS_PER_ITERATION = 256 * 24   # the baseline's 256 worlds x 24 steps


def write_curve(progress: Path, out: Path, num_envs: int, minutes: float, baseline: Path | None = None,
                steps_per_env: int = 24, baseline_label: str = "before the audit fixes") -> dict:
    """CSV, PNG (episode length, tracking reward per term, action std, learning rate, KL; ``baseline``'s curve
    beside where it has the column) and summary.json of a run's progress.jsonl."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    rows = jsonio.read_lines(progress)   # a run killed mid-line leaves its last line out
    df = pd.DataFrame(rows).apply(pd.to_numeric)  # null (no episode ended yet) -> NaN
    df["minutes"] = _elapsed_minutes(df, num_envs * steps_per_env)
    df.to_csv(out / "learning_curve.csv", index=False)
    base = pd.read_csv(baseline) if baseline is not None and baseline.exists() else None
    if base is not None:
        base["minutes"] = _elapsed_minutes(base, BASELINE_STEPS_PER_ITERATION)
    terms = sorted(c for c in df.columns if c.startswith("reward/motion_"))
    panels = [("mean_episode_length", "mean episode length (steps)"), ("tracking_reward", "tracking reward per s"),
              (None, "tracking terms per s"), ("action_std", "action std"), ("learning_rate", "learning rate"),
              ("mean_kl", "mean KL")]
    fig, axes = plt.subplots(2, 3, figsize=(15, 7.5))
    for ax, (col, label) in zip(axes.flat, panels):
        if col is None:
            for t in terms:
                ax.plot(df.minutes, df[t].rolling(10, min_periods=1).mean(), label=t.removeprefix("reward/motion_"))
            ax.legend(fontsize=7)
        else:
            ax.plot(df.minutes, df[col], label="this run", lw=1, zorder=2)
            if base is not None and col in base:
                ax.plot(base.minutes, base[col], label=baseline_label, lw=1, color="0.6", zorder=1)
                ax.legend(fontsize=8)
        if col == "learning_rate":
            ax.axhline(1e-5, ls=":", color="k", lw=0.8)
            ax.set_yscale("log")
        ax.set(xlabel="wall-clock minutes", ylabel=label)
        ax.grid(alpha=0.3)
    fig.suptitle(f"robonaldo train stage=1 on CPU: {num_envs} worlds, {minutes:g} min budget, {len(df)} iterations "
                 "(dotted: rsl-rl's learning-rate floor 1e-5)")
    fig.tight_layout()
    fig.savefig(out / "learning_curve.png", dpi=110)
    first, last = df.head(20).mean(numeric_only=True), df.tail(20).mean(numeric_only=True)
    summary = {"iterations": len(df), "minutes": float(df.minutes.iloc[-1]),
               "episode_length_first20": first.mean_episode_length, "episode_length_last20": last.mean_episode_length,
               "tracking_first20": first.tracking_reward, "tracking_last20": last.tracking_reward,
               "learning_rate_last20": last.get("learning_rate"), "mean_kl_last20": last.get("mean_kl"),
               "action_std_last20": last.action_std, "env_steps_per_s_median": float(df.env_steps_per_s.median())}
    summary = {k: (None if v is None or v != v else float(v)) for k, v in summary.items()}  # NaN is not JSON
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False))
    print(json.dumps(summary, indent=2))
    return summary


def _elapsed_minutes(df, steps_per_iteration: int):
    """Wall-clock minutes at each iteration: the recorded ``elapsed_s``, else summed from env steps per second."""
    if "elapsed_s" in df:
        return df.elapsed_s / 60.0
    return (steps_per_iteration / df.env_steps_per_s).cumsum() / 60.0


if __name__ == "__main__":
    main()
