"""``robonaldo bench``: physics throughput of each layer, measured side by side on the same worlds,
model, solver settings, initial states and controls; medians over ``bench.repeats``."""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np
import torch
from mujoco import rollout

from robonaldo import jsonio
from robonaldo.config import Config
from robonaldo.physics import make_backend
from robonaldo.scene import build_scene, reset_qpos


def _median_seconds(fn: Callable[[], None], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run_bench(cfg: Config, run_dir: Path | None = None) -> dict:
    n, steps, k = cfg.bench.num_envs, cfg.bench.steps, cfg.sim.decimation
    scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
    model = scene.model
    backend = make_backend(scene, cfg.sim, n)
    nthread = backend.nthread
    rng = np.random.default_rng(cfg.seed)
    q0 = np.tile(reset_qpos(scene, cfg.robot, cfg.scene), (n, 1))
    ctrl = q0[:, 7:7 + model.nu] + 0.05 * rng.standard_normal((n, model.nu))

    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)),
                       mujoco.mjtState.mjSTATE_FULLPHYSICS)
    data.qpos[:] = q0[0]
    mujoco.mj_forward(model, data)
    init = np.zeros((n, mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    for i in range(n):
        data.qpos[:] = q0[i]
        mujoco.mj_getState(model, data, init[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    raw_ctrl = np.repeat(ctrl[:, None, :], steps * k, axis=1)
    raw_state = np.zeros((n, steps * k, init.shape[1]))
    raw_sens = np.zeros((n, steps * k, model.nsensordata))
    datas = [mujoco.MjData(model) for _ in range(nthread)]
    models = [model] * n

    with rollout.Rollout(nthread=nthread) as pool:
        def raw():
            pool.rollout(models, datas, init, raw_ctrl, skip_checks=True, nstep=steps * k,
                         state=raw_state, sensordata=raw_sens)

        raw()  # warm-up
        t_raw = _median_seconds(raw, cfg.bench.repeats)

    q0_t, qd0_t, ctrl_t = torch.from_numpy(q0), torch.zeros(n, model.nv, dtype=torch.float64), torch.from_numpy(ctrl)
    all_ids = torch.arange(n)

    def backend_steps():
        backend.reset(all_ids, q0_t, qd0_t)
        for _ in range(steps):
            backend.step(ctrl_t)

    backend_steps()
    t_backend = _median_seconds(backend_steps, cfg.bench.repeats)
    backend.close()

    env_seconds = _env_seconds(cfg, n, steps)

    phys = n * steps * k
    rows = {
        "raw_rollout": {"seconds": t_raw, "phys_steps_per_s": phys / t_raw, "env_steps_per_s": n * steps / t_raw},
        "backend_step": {"seconds": t_backend, "phys_steps_per_s": phys / t_backend,
                         "env_steps_per_s": n * steps / t_backend},
    }
    if env_seconds is not None:
        rows["env_step"] = {"seconds": env_seconds, "phys_steps_per_s": phys / env_seconds,
                            "env_steps_per_s": n * steps / env_seconds}
    ppo_seconds = _ppo_iteration_seconds(cfg, n)
    if ppo_seconds is not None:
        steps_ppo = cfg.method.ppo.num_steps_per_env
        rows["ppo_iteration"] = {"seconds": ppo_seconds, "phys_steps_per_s": n * steps_ppo * k / ppo_seconds,
                                 "env_steps_per_s": n * steps_ppo / ppo_seconds}
    for r in rows.values():
        r["ratio_to_raw"] = r["phys_steps_per_s"] / rows["raw_rollout"]["phys_steps_per_s"]
    result = {"num_envs": n, "steps": steps, "decimation": k, "nthread": nthread, "repeats": cfg.bench.repeats,
              "timestep": cfg.sim.timestep, "solver": cfg.sim.solver, "mujoco": mujoco.__version__,
              "torch": torch.__version__, "rows": rows,
              "note": "backend_step includes resets of all worlds once per repeat; env_step is SoccerEnv.step "
                      "with zero actions (observations, rewards, terminations, resets included); ppo_iteration is one rsl-rl "
                      "iteration (num_steps_per_env steps with policy inference, then the PPO update); ratios are "
                      "throughputs relative to raw rollout"}
    _print_table(result)
    if run_dir is not None:
        jsonio.write(Path(run_dir) / "bench.json", result)
    return result


def _env_seconds(cfg: Config, n: int, steps: int) -> float | None:
    """Median time of ``steps`` full environment steps, or None when no motion is available."""
    from robonaldo.env import SoccerEnv
    from robonaldo.motion.format import MotionFormatError

    try:
        env = SoccerEnv(cfg, num_envs=n)
    except MotionFormatError as e:
        print(f"env_step skipped: {e}")
        return None
    actions = torch.zeros(n, env.num_actions)

    def run():
        for _ in range(steps):
            env.step(actions)

    run()
    seconds = _median_seconds(run, cfg.bench.repeats)
    env.close()
    return seconds


def _ppo_iteration_seconds(cfg: Config, n: int) -> float | None:
    """Median wall time of one PPO iteration (rollout of num_steps_per_env steps + update)."""
    import contextlib
    import io

    from rsl_rl.runners import OnPolicyRunner

    from robonaldo.env import SoccerEnv
    from robonaldo.motion.format import MotionFormatError
    from robonaldo.train import train_cfg_dict

    try:
        env = SoccerEnv(cfg, num_envs=n)
    except MotionFormatError:
        return None
    with contextlib.redirect_stdout(io.StringIO()):
        runner = OnPolicyRunner(env, train_cfg_dict(cfg), log_dir=None, device=cfg.device)
        runner.learn(1)
        seconds = _median_seconds(lambda: runner.learn(1), cfg.bench.repeats)
    env.close()
    return seconds


def _print_table(result: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"robonaldo bench: {result['num_envs']} worlds x {result['steps']} control steps "
                    f"(decimation {result['decimation']}, {result['nthread']} threads, median of {result['repeats']})")
    for col in ("layer", "seconds", "physics steps/s", "env steps/s", "ratio to raw"):
        t.add_column(col, justify="right")
    for name, r in result["rows"].items():
        t.add_row(name, f"{r['seconds']:.3f}", f"{r['phys_steps_per_s']:,.0f}", f"{r['env_steps_per_s']:,.0f}",
                  f"{r['ratio_to_raw']:.3f}")
    Console().print(t)
