"""What limits a CPU training, measured: from runs' progress.jsonl (the trainer's per-iteration log) and an eval of a
checkpoint from frame 0 (its episodes.parquet), write one figure and one JSON:

- the learning rate and the KL that holds it (rsl-rl's adaptive schedule halves or raises the rate around the KL
  target, with a floor of 1e-5), per run, so runs of different worlds per iteration compare;
- each tracking term's share of its maximum (the weight) at the start and end of the window: which terms stall;
- where episodes end along the reference, and why: the frame at which each eval episode fell, by the termination
  that ended it (episodes.parquet's ``ended_by``; the EEF Delta p_z termination split by the end effector farthest
  from the reference and whether it was below or above it), against the motion's strike frame (a fall before the
  strike: the support phase; after: the follow-through and the landing).

    python benchmarks/learning_limits.py --runs RUN_DIR [RUN_DIR ...] --eval EVAL_DIR --out docs/learning_limits

Not a CI test (a test runs it on tiny data).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from robonaldo.core import jsonio
from robonaldo.results.metrics import end_effector_side

WINDOW = 50   # iterations averaged at the start and at the end of a run


def _mean(rows: list[dict], key: str) -> float:
    vals = [r[key] for r in rows if r.get(key) is not None and not (isinstance(r[key], float) and math.isnan(r[key]))]
    return float(np.mean(vals)) if vals else math.nan


def run_summary(run_dir: Path, weights: dict[str, float]) -> dict:
    """KL, learning rate, episode length and the tracking terms (as a share of their weight x episode length
    ratio) at the start and end of one run."""
    rows = jsonio.read_lines(run_dir / "progress.jsonl")
    if not rows:
        raise SystemExit(f"{run_dir}: no progress.jsonl rows")
    first, last = rows[:WINDOW], rows[-WINDOW:]
    terms = sorted({k[len("reward/"):] for r in rows for k in r if k.startswith("reward/motion_")})
    out = {"run": str(run_dir), "iterations": rows[-1]["iteration"] + 1, "hours": rows[-1]["elapsed_s"] / 3600,
           "steps_per_iteration": None, "terms": {}}
    for name, part in (("start", first), ("end", last)):
        out[name] = {k: _mean(part, k) for k in ("mean_episode_length", "mean_kl", "learning_rate", "action_std",
                                                 "tracking_reward", "env_steps_per_s")}
        out[name]["lr_at_floor"] = float(np.mean([r["learning_rate"] <= 1.0001e-5 for r in part]))
    for t in terms:   # episode sums (x dt) per term over the mean episode length: the per-step reward, / weight
        per = {}
        for name, part in (("start", first), ("end", last)):
            length = out[name]["mean_episode_length"]
            value = _mean(part, f"reward/{t}")
            per[name] = value / weights.get(t, math.nan) if length == length and length > 0 else math.nan
        per["gain"] = per["end"] - per["start"]
        out["terms"][t] = per
    return out


def fall_frames(eval_dir: Path) -> dict:
    import pandas as pd

    df = pd.read_parquet(eval_dir / "episodes.parquet")
    fell = df[~df.alive.astype(bool)]
    causes = fell.ended_by.fillna("").replace("", "unrecorded") if "ended_by" in fell else \
        pd.Series("unrecorded", index=fell.index)   # an eval from before episodes recorded their termination
    if "worst_ee" in fell:   # the EEF Delta p_z termination by end effector and side
        eef = causes == "end_effector_height"
        side = end_effector_side(fell.worst_ee_dz)
        causes = causes.where(~eef, "end_effector_height: " + fell.worst_ee.astype(str).str.removesuffix("_link")
                              + " " + side)
    frames = fell.end_frame if "end_frame" in fell else fell.length_steps   # the reference frame (from frame 0)
    return {"episodes": int(len(df)), "fell": int(len(fell)), "alive": float(100 * df.alive.astype(bool).mean()),
            "fall_frames": frames.astype(int).tolist(), "causes": causes.tolist(),
            "failures": df.failure.value_counts().to_dict()}


def by_cause(falls: dict, strike: int) -> dict:
    """Per termination: how many falls, their frame quartiles, how many before the strike frame."""
    frames, causes = np.array(falls["fall_frames"], dtype=int), np.array(falls["causes"], dtype=object)
    out = {}
    for c in sorted(set(causes.tolist())):
        f = frames[causes == c]
        out[c] = {"falls": int(len(f)), "frame_quartiles": np.percentile(f, [25, 50, 75]).tolist(),
                  "before_strike": int((f < strike).sum())}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=Path, nargs="+", required=True, help="training run dirs (progress.jsonl)")
    ap.add_argument("--labels", nargs="*", default=None)
    ap.add_argument("--eval", type=Path, default=None, help="an eval dir (episodes.parquet) of a checkpoint")
    ap.add_argument("--strike-frame", type=int, default=None, help="default: the motion's")
    ap.add_argument("--out", type=Path, default=Path("outputs/learning_limits"))
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from robonaldo.cli.compose import compose_config
    from robonaldo.motion.paths import load_motion

    cfg = compose_config([])
    weights = {k: t.weight for k, t in cfg.reward.motion.items() if t is not None}
    strike = args.strike_frame if args.strike_frame is not None else load_motion(cfg.motion).strike_frame
    labels = args.labels or [p.name for p in args.runs]
    summaries = [run_summary(p, weights) for p in args.runs]
    falls = fall_frames(args.eval) if args.eval else None
    args.out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 3 if falls else 2, figsize=(16 if falls else 11, 4.2))
    for p, label in zip(args.runs, labels):
        rows = jsonio.read_lines(p / "progress.jsonl")
        it = [r["iteration"] for r in rows]
        ax[0].plot(it, [r["learning_rate"] for r in rows], lw=0.8, label=f"{label}: learning rate")
        ax[0].plot(it, [r["mean_kl"] for r in rows], lw=0.6, alpha=0.6, label=f"{label}: mean KL")
    ax[0].axhline(cfg.method.ppo.desired_kl, color="k", ls="--", lw=0.8, label="KL target")
    ax[0].axhline(1e-5, color="r", ls=":", lw=0.8, label="rsl-rl's lr floor")
    ax[0].set_yscale("log")
    ax[0].set_xlabel("iteration")
    ax[0].legend(fontsize=7)
    ax[0].set_title("adaptive learning rate and the KL that holds it")
    names = sorted(summaries[0]["terms"])
    x = np.arange(len(names))
    width = 0.8 / (2 * len(summaries))
    for i, (s, label) in enumerate(zip(summaries, labels)):
        ax[1].bar(x + (2 * i) * width, [s["terms"][n]["start"] for n in names], width, alpha=0.5,
                  label=f"{label}: first {WINDOW} it")
        ax[1].bar(x + (2 * i + 1) * width, [s["terms"][n]["end"] for n in names], width, label=f"{label}: last {WINDOW}")
    ax[1].set_xticks(x + 0.4 - width / 2, [n.removeprefix("motion_") for n in names], rotation=30, fontsize=8)
    ax[1].set_ylabel("episode sum / weight")
    ax[1].set_title("tracking terms: start vs end of training")
    ax[1].legend(fontsize=7)
    if falls:
        causes = sorted(set(falls["causes"]))
        frames = np.array(falls["fall_frames"], dtype=int)
        ax[2].hist([frames[np.array(falls["causes"], dtype=object) == c] for c in causes], bins=40, stacked=True,
                   label=causes)
        ax[2].axvline(strike, color="k", ls="--", label=f"strike frame {strike}")
        ax[2].set_xlabel("frame of the fall (eval from frame 0)")
        ax[2].set_ylabel("episodes")
        ax[2].set_title(f"where episodes end: {falls['fell']} of {falls['episodes']} fell")
        ax[2].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "learning_limits.png", dpi=110)
    result = {"runs": dict(zip(labels, summaries)), "strike_frame": strike}
    if falls:
        frames = np.array(falls["fall_frames"]) if falls["fall_frames"] else np.zeros(0)
        result["eval"] = {**{k: v for k, v in falls.items() if k not in ("fall_frames", "causes")},
                          "fall_frame_quartiles": np.percentile(frames, [25, 50, 75]).tolist() if len(frames) else None,
                          "fell_before_strike": int((frames < strike).sum()), "by_termination": by_cause(falls, strike)}
    jsonio.write(args.out / "learning_limits.json", result)
    print(json.dumps(jsonio.finite_or_none({k: v for k, v in result.items() if k != "runs"}), indent=1))
    for label, s in result["runs"].items():
        print(label, {k: float(f"{v:.3g}") if isinstance(v, float) else v for k, v in s["end"].items()})


if __name__ == "__main__":
    main()
