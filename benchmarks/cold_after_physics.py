"""Why the env step's torch work is slower than the same ops hot: the physics evicts the code, not the data.

    python benchmarks/cold_after_physics.py [--num-envs 256] [--repeats 40] [--json PATH] [overrides ...]

Times the environment's state read (its NaN guard alone, and the whole ``_read_state``) in four situations, each
the median over ``--repeats`` physics steps:

- ``after_physics``: right after ``backend.step``, as in ``env.step``;
- ``after_same_ops_on_other_data``: after a physics step, once the same ops have run on copies of the state;
- ``after_numpy_read``: after a physics step, once numpy has summed the fresh state arrays (the data is warm);
- ``hot``: the same call again.

If warming the data does not help and warming the code does, the cost is the code paths (instruction caches,
branch predictors, dispatch tables) that the physics has evicted, so it scales with how many kinds of op a step
runs rather than with the data's size. Prints a table and, with ``--json``, writes the medians (us).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import torch


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--num-envs", type=int, default=256)
    ap.add_argument("--repeats", type=int, default=40)
    ap.add_argument("--json", default=None, help="also write the medians (us) here")
    ap.add_argument("overrides", nargs="*", help="Hydra overrides of the environment's config")
    args = ap.parse_args()

    from robonaldo.cli.compose import compose_config
    from robonaldo.task.env import SoccerEnv, _finite_float32
    from robonaldo.sim.physics.cpu import CpuRolloutBackend

    env = SoccerEnv(compose_config(args.overrides), num_envs=args.num_envs)
    b, ctrl = env.backend, env.ctrl.clone()
    if not isinstance(b, CpuRolloutBackend):
        raise SystemExit(f"cold_after_physics.py measures the CPU backend (sim.backend=cpu); this config gives "
                         f"{type(b).__name__}")

    def raw():
        return b.qpos, b.qvel, b.sensordata, env.layout.substep_columns(b.sensordata_substeps)

    def guard():
        _finite_float32(raw(), env.device)

    def timed(fn) -> float:
        t = time.perf_counter()
        fn()
        return (time.perf_counter() - t) * 1e6

    copies = tuple(x.clone() for x in raw())
    warm = {"after_same_ops_on_other_data": lambda: _finite_float32(copies, env.device),
            "after_numpy_read": lambda: float(b._state.sum() + b._sens.sum() + b._out_sens.sum())}
    results: dict[str, dict[str, list[float]]] = {name: {k: [] for k in ("after_physics", *warm, "hot")}
                                                  for name in ("nan_guard", "read_state")}
    with torch.inference_mode():
        for _ in range(args.repeats):
            for name, fn in (("nan_guard", guard), ("read_state", env._read_state)):
                b.step(ctrl)
                results[name]["after_physics"].append(timed(fn))
                for situation, prepare in warm.items():
                    b.step(ctrl)
                    prepare()
                    results[name][situation].append(timed(fn))
                results[name]["hot"].append(timed(fn))
    env.close()
    medians = {name: {k: round(statistics.median(v), 1) for k, v in rows.items()} for name, rows in results.items()}
    situations = list(medians["nan_guard"])
    print(f"{'us (median of ' + str(args.repeats) + ')':<32}" + "".join(f"{n:>14}" for n in medians))
    for s in situations:
        print(f"{s:<32}" + "".join(f"{medians[n][s]:>14.1f}" for n in medians))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"num_envs": args.num_envs, "repeats": args.repeats, "median_us": medians}, f, indent=1)


if __name__ == "__main__":
    main()
