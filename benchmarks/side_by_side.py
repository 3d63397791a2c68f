"""Two or more trainings run side by side (same start, same machine, same wall time), compared.

Each ``--arm LABEL RUN_DIR EVAL_DIR``: a training run dir (its ``progress.jsonl``) and a ``robonaldo eval`` run dir
of its final checkpoint (``summary.json``, ``episodes.parquet``). Per arm:

- the training curve of this piece: mean episode length and the action noise std, and each tracking term divided by
  its weight (so arms that weight a term differently compare on the same 0-1 scale), against the piece's wall-clock
  hours;
- the eval: alive, contact, 1.0 m success, shot error, and the terminations that ended the episodes;
- with ``--approach``: the anchor's world x over the reference's frames in free-kick episodes from frame 0, against
  the reference's (``strike_demand.policy_swing``): whether the robot walks the approach.

    python benchmarks/side_by_side.py --arm "paper 0.1" RUN_A EVAL_A --arm "anchor 0.5" RUN_B EVAL_B \
        --approach --out docs/side_by_side

Writes side_by_side.json and side_by_side.png and prints a Markdown table. Not a CI test (a test runs it on tiny
runs).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from robonaldo.core import jsonio

sys.path.insert(0, str(Path(__file__).parent))
from strike_demand import policy_swing  # noqa: E402 - a script beside this one

METRICS = (("alive", "alive %"), ("contact", "contact %"), ("success_10", "1.0 m success %"),
           ("shot_error", "shot error m"), ("peak_speed", "peak speed m/s"))
SMOOTH = 25   # iterations of the running median on the curves


def term_weights(run_dir: Path) -> dict[str, float]:
    """Each motion term's weight in the run (its config's, x the stage's w_motion; before dt, as
    learning_limits.py divides by)."""
    import yaml

    cfg = yaml.safe_load((run_dir / ".hydra" / "config.yaml").read_text())
    return {t: float(v["weight"]) * float(cfg["stage"]["w_motion"]) for t, v in cfg["reward"]["motion"].items() if v}


def arm_curve(run_dir: Path) -> dict:
    """This piece's curve: hours, iterations, episode length and each motion term's episode reward / its weight."""
    rows = jsonio.read_lines(run_dir / "progress.jsonl")
    weights = term_weights(run_dir)
    terms = sorted({k.removeprefix("reward/") for r in rows for k in r if k.startswith("reward/motion_")})
    return {"iteration": [r["iteration"] for r in rows], "hours": [r["elapsed_s"] / 3600 for r in rows],
            "mean_episode_length": [r["mean_episode_length"] for r in rows],
            "action_std": [r.get("action_std", np.nan) for r in rows],
            "weights": {t: weights.get(t) for t in terms},
            "terms": {t: [r.get(f"reward/{t}", np.nan) / weights[t] if weights.get(t) else np.nan for r in rows]
                      for t in terms}}


def running_median(x: list[float], n: int = SMOOTH) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    return np.array([np.nanmedian(a[max(0, i - n + 1):i + 1]) for i in range(len(a))])


def arm(label: str, run_dir: Path, eval_dir: Path, approach: bool, num_envs: int) -> dict:
    summary = json.loads((eval_dir / "summary.json").read_text())
    out = {"label": label, "run_dir": str(run_dir), "eval_dir": str(eval_dir), "checkpoint": summary["checkpoint"],
           "episodes": summary["episodes"], **{m: summary.get(m) for m, _ in METRICS},
           "ended_by": summary.get("ended_by"), "terminations": summary.get("terminations"),
           "deviations": (summary.get("training") or {}).get("deviations"),
           "curve": arm_curve(run_dir)}
    if approach:   # the strike of the motion the checkpoint was trained on
        from robonaldo.cli.compose import compose_config
        from robonaldo.motion.paths import load_motion

        strike = load_motion(compose_config([f"motion={summary['lineage']['motion']}"]).motion).strike_frame
        swing = policy_swing(summary["checkpoint"], num_envs, (0, strike),
                             f"stage{summary['lineage']['stage']}_free_kick",
                             (summary.get("terminations") or {}).get("from", "checkpoint"))   # as the eval ended them
        out["approach"] = {k: swing[k] for k in ("frame", "alive", "anchor_x", "anchor_x_ref", "ball_x")}
        out["approach"]["strike_frame"] = strike
        at = swing["frame"].index(strike) if strike in swing["frame"] else -1
        out["anchor_behind_reference_at_strike"] = swing["anchor_x_ref"][at] - swing["anchor_x"][at] \
            if swing["frame"] else None
    return out


def markdown(arms: list[dict]) -> str:
    cols = ["arm", "iterations", "hours", *[name for _, name in METRICS], "behind ref. at strike (m)", "ended by"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for a in arms:
        c = a["curve"]
        ended = ", ".join(f"{k} {v}" for k, v in sorted((a["ended_by"] or {}).items(), key=lambda kv: -kv[1]))
        behind = a.get("anchor_behind_reference_at_strike")
        lines.append("| " + " | ".join([
            a["label"], str(len(c["iteration"])), f"{c['hours'][-1]:.2f}" if c["hours"] else "--",
            *["--" if a[m] is None else f"{a[m]:.{3 if m == 'shot_error' else 1}f}" for m, _ in METRICS],
            "--" if behind is None else f"{behind:.2f}", ended or "--"]) + " |")
    return "\n".join(lines)


def plot(arms: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    approach = all("approach" in a for a in arms)
    fig, ax = plt.subplots(1, 4 if approach else 3, figsize=(24 if approach else 18, 4.4))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    noise = ax[0].twinx()
    for a, color in zip(arms, colors):
        c = a["curve"]
        ax[0].plot(c["hours"], running_median(c["mean_episode_length"]), color=color, label=a["label"])
        noise.plot(c["hours"], c["action_std"], color=color, ls=":", lw=1)
        for term, ls in (("motion_anchor_pos", "-"), ("motion_body_pos", "--")):
            if term in c["terms"]:
                ax[1].plot(c["hours"], running_median(c["terms"][term]), color=color, ls=ls,
                           label=f"{a['label']}: {term} (weight {c['weights'][term]:g})")
    ax[0].set_xlabel("hours of this piece")
    ax[0].set_ylabel(f"mean training episode length (steps; running median of {SMOOTH})")
    noise.set_ylabel("action noise std (dotted)")
    noise.set_ylim(bottom=0)
    ax[0].set_title("training: episode length and action noise")
    ax[0].legend(fontsize=8)
    ax[1].set_xlabel("hours of this piece")
    ax[1].set_ylabel("episode reward of the term / its weight")
    ax[1].set_title("training: tracking terms on one scale")
    ax[1].legend(fontsize=7)
    names = [name for _, name in METRICS[:3]]
    x = np.arange(len(names))
    width = 0.8 / len(arms)
    for i, (a, color) in enumerate(zip(arms, colors)):
        vals = [a[m] or 0.0 for m, _ in METRICS[:3]]
        bars = ax[2].bar(x + i * width, vals, width, color=color, label=f"{a['label']} ({a['episodes']} episodes)")
        ax[2].bar_label(bars, fmt="%.1f", fontsize=7)
    ax[2].set_xticks(x + 0.4 - width / 2, names)
    ax[2].set_ylabel("%")
    ax[2].set_title("eval: free kicks from frame 0")
    ax[2].legend(fontsize=8)
    if approach:
        for a, color in zip(arms, colors):
            p = a["approach"]
            ax[3].plot(p["frame"], p["anchor_x"], color=color, label=f"{a['label']}: anchor x")
        p = arms[0]["approach"]
        ax[3].plot(p["frame"], p["anchor_x_ref"], "k--", label="reference anchor x")
        ax[3].plot(p["frame"], p["ball_x"], color="0.5", ls=":", label="ball x")
        ax[3].axvline(p["strike_frame"], color="k", ls=":", lw=0.8)
        ax[3].set_xlabel("reference frame")
        ax[3].set_ylabel("m (world, mean over worlds alive)")
        ax[3].set_title("the approach: does the robot walk with the reference?")
        ax[3].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--arm", nargs=3, action="append", required=True, metavar=("LABEL", "RUN_DIR", "EVAL_DIR"))
    ap.add_argument("--approach", action="store_true", help="also roll each checkpoint out for the approach")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--out", type=Path, default=Path("outputs/side_by_side"))
    args = ap.parse_args()
    arms = [arm(label, Path(r), Path(e), args.approach, args.num_envs) for label, r, e in args.arm]
    args.out.mkdir(parents=True, exist_ok=True)
    plot(arms, args.out / "side_by_side.png")
    jsonio.write(args.out / "side_by_side.json", {"arms": arms})
    print(markdown(arms))
    print(f"wrote {args.out / 'side_by_side.png'} and {args.out / 'side_by_side.json'}")


if __name__ == "__main__":
    main()
