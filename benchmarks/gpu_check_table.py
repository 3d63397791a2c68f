"""The table of ``benchmarks/gpu_check.sh``: every bench row, train-inclusive throughput, GPU memory and the
4-minute learning curve, against the goals for an H100 (``GOALS``). Also ``table.json`` beside."""

from __future__ import annotations

import json
import sys
from pathlib import Path

# Goals for one H100 (issue "GPU backend"): env_step at least 60% of physics_only, train-inclusive 160k env steps/s
GOALS = {"env_step / physics_only": 0.60, "train-inclusive env steps/s": 160_000.0}


def table(out: Path) -> list[tuple[str, str, str]]:
    bench = json.loads((out / "bench" / "bench.json").read_text())
    curve = json.loads((out / "curve" / "summary.json").read_text())
    rows = bench["rows"]
    lines = [(f"{name} ({bench['num_envs']} worlds)", f"{r['env_steps_per_s']:,.0f} env steps/s",
              f"{r['phys_steps_per_s']:,.0f} phys steps/s") for name, r in rows.items()]
    ratio = rows["env_step"]["env_steps_per_s"] / rows["physics_only"]["env_steps_per_s"]
    train = curve["env_steps_per_s_median"]
    lines += [("env_step / physics_only", f"{ratio:.2f}", _goal(ratio, GOALS["env_step / physics_only"])),
              ("train-inclusive (bench ppo_iteration)", f"{rows['ppo_iteration']['env_steps_per_s']:,.0f} env steps/s",
               _goal(rows["ppo_iteration"]["env_steps_per_s"], GOALS["train-inclusive env steps/s"])),
              ("train-inclusive (4-min run, median)", f"{train:,.0f} env steps/s",
               _goal(train, GOALS["train-inclusive env steps/s"]))]
    mem = bench.get("gpu_memory", {})
    lines += [("GPU memory, bench peak", f"{mem.get('total_peak_mib', float('nan')):,.0f} MiB",
               ", ".join(f"{k} {v:,.0f}" for k, v in mem.items() if k != "total_peak_mib"))]
    lines += [("learning curve: iterations in 4 min", f"{curve['iterations']:.0f}", f"{curve['minutes']:.1f} min"),
              ("episode length first 20 -> last 20", f"{curve['episode_length_first20']:.1f} -> "
               f"{curve['episode_length_last20']:.1f}", str(out / "curve" / "learning_curve.png")),
              ("tracking first 20 -> last 20", f"{curve['tracking_first20']:.3f} -> {curve['tracking_last20']:.3f}",
               str(out / "curve" / "learning_curve.csv"))]
    return lines


def _goal(value: float, goal: float) -> str:
    return f"goal >= {goal:,.2f}: {'met' if value >= goal else 'NOT met'}" if goal < 10 else \
        f"goal >= {goal:,.0f}: {'met' if value >= goal else 'NOT met'}"


def main() -> None:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "outputs/gpu_check")
    lines = table(out)
    gpu = (out / "gpu.txt").read_text().strip() if (out / "gpu.txt").exists() else "unknown GPU"
    widths = [max(len(row[i]) for row in lines) for i in range(3)]
    print(f"gpu_check on {gpu}")
    for row in lines:
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths)))
    (out / "table.json").write_text(json.dumps({"gpu": gpu, "rows": lines}, indent=1))


if __name__ == "__main__":
    main()
