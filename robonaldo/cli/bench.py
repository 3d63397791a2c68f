"""``robonaldo bench``: throughput of each layer, measured side by side in one run on the same worlds, model,
solver settings, initial states and controls; medians (with min and max) over ``bench.repeats`` (raw rollout
and the backend alternate repeat by repeat).

Rows: raw ``mujoco.rollout`` (one call for all steps), the backend (one call per control step), the full
environment step (with the share of its time spent in its own backend calls: the physics it runs), and one PPO
iteration split into environment steps, policy inference (the actor), value estimates (the critic), the rest of
PPO's ``act``, storage and the update; with ``sim.backend=warp`` also ``physics_only`` (bare ``mjw.step`` calls,
a CUDA graph on cuda) and the GPU memory. On cuda every timing ends with a device synchronize. Optionally the
same with another process busy on a core (``bench.busy``), a scaling table over worlds, rollout threads and
torch threads (``bench.scaling``), and resident memory per world (``bench.memory``). The throughput
targets (``TARGETS``) are printed as met or not.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np
import torch
from mujoco import rollout

from robonaldo.core import jsonio
from robonaldo.core.config import Config
from robonaldo.core.threads import SHORT_SPIN, resolve as thread_count
from robonaldo.sim.physics import make_backend
from robonaldo.sim.scene import build_scene, reset_qpos


# The throughput targets, as ratios measured side by side in one run (medians of the repeats)
TARGETS = {"backend_step / raw_rollout": (">=", 0.90),
           "env_step / backend_step (its own backend calls)": (">=", 0.85),
           "env_step / backend_step (its own backend calls, busy core)": (">=", 0.85),
           "policy inference / ppo_iteration": ("<=", 0.05)}


def _sync(device) -> None:
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize(device)


def _times(fn: Callable[[], None], repeats: int, device="cpu") -> list[float]:
    out = []
    for _ in range(repeats):
        _sync(device)
        t0 = time.perf_counter()
        fn()
        _sync(device)
        out.append(time.perf_counter() - t0)
    return out


def _interleaved(fns: dict[str, Callable[[], None]], repeats: int, device="cpu") -> dict[str, list[float]]:
    """Times of each function, alternating them repeat by repeat (after one untimed call each), so that a slow
    stretch of a shared machine falls on all of them rather than on whichever ran then."""
    for fn in fns.values():
        fn()
    out = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            out[name] += _times(fn, 1, device)
    return out


def _row(times: list[float], env_steps: int, decimation: int) -> dict:
    med = statistics.median(times)
    return {"seconds": med, "seconds_min": min(times), "seconds_max": max(times),
            "env_steps_per_s": env_steps / med, "phys_steps_per_s": env_steps * decimation / med,
            "env_steps_per_s_min": env_steps / max(times), "env_steps_per_s_max": env_steps / min(times)}


def _raw_and_backend(cfg: Config, n: int, steps: int) -> dict[str, list[float]]:
    """Times of raw rollout (the CPU engine, the reference of every run), the backend and, for MuJoCo Warp, its
    bare physics."""
    k = cfg.sim.decimation
    scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
    model = scene.model
    backend = make_backend(scene, cfg.sim, n, cfg.device)
    nthread = thread_count(cfg.sim.nthread)
    rng = np.random.default_rng(cfg.seed)
    q0 = np.tile(reset_qpos(scene, cfg.robot, cfg.scene), (n, 1))
    ctrl = q0[:, 7:7 + model.nu] + 0.05 * rng.standard_normal((n, model.nu))
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    data = mujoco.MjData(model)
    init = np.zeros((n, mujoco.mj_stateSize(model, full)))
    for i in range(n):
        data.qpos[:] = q0[i]
        mujoco.mj_forward(model, data)
        mujoco.mj_getState(model, data, init[i], full)
    raw_ctrl = np.repeat(ctrl[:, None, :], steps * k, axis=1)
    raw_state = np.zeros((n, steps * k, init.shape[1]))
    raw_sens = np.zeros((n, steps * k, model.nsensordata))
    datas = [mujoco.MjData(model) for _ in range(nthread)]
    dev = backend.device
    q0_t, ctrl_t = torch.from_numpy(q0).to(dev), torch.from_numpy(ctrl).to(dev)
    qd0_t, ids = torch.zeros(n, model.nv, dtype=torch.float64, device=dev), torch.arange(n, device=dev)

    def backend_steps():
        backend.reset(ids, q0_t, qd0_t)
        for _ in range(steps):
            backend.step(ctrl_t)

    with rollout.Rollout(nthread=nthread) as pool:
        def raw():
            pool.rollout([model] * n, datas, init, raw_ctrl, control_spec=mujoco.mjtState.mjSTATE_CTRL,
                         skip_checks=True, nstep=steps * k, state=raw_state, sensordata=raw_sens)

        out = _interleaved({"raw_rollout": raw, "backend_step": backend_steps}, cfg.bench.repeats, dev)
    if hasattr(backend, "physics_only"):
        def physics():
            backend.reset(ids, q0_t, qd0_t)
            for _ in range(steps):
                backend.physics_only(ctrl_t)

        physics()
        out["physics_only"] = _times(physics, cfg.bench.repeats, dev)
    backend.close()
    return out


def _make_env(cfg: Config, n: int):
    from robonaldo.task.env import SoccerEnv

    return SoccerEnv(cfg, num_envs=n)


def _env_times(cfg: Config, n: int, steps: int, backend_time: list | None = None) -> list[float]:
    """``steps`` full environment steps with zero actions (observations, rewards, terminations, resets).
    ``backend_time``: filled with the seconds spent in the backend's calls (its step and its resets) during each
    repeat: the environment's own physics, measured side by side with the step that runs it (not on cuda, where
    the step is asynchronous: timing it would need a synchronize per step)."""
    env = _make_env(cfg, n)
    if env.device.type == "cuda":
        backend_time = None
    actions = torch.zeros(n, env.num_actions, device=env.device)
    inside = [0.0]

    def timed(fn):
        def call(*args):
            t0 = time.perf_counter()
            fn(*args)
            inside[0] += time.perf_counter() - t0
        return call

    env.backend.step, env.backend.reset = timed(env.backend.step), timed(env.backend.reset)

    def run():
        inside[0] = 0.0
        with torch.inference_mode():   # as rsl-rl's rollout (and eval, play) step it
            for _ in range(steps):
                env.step(actions)
        if backend_time is not None:
            backend_time.append(inside[0])

    run()
    if backend_time is not None:
        backend_time.clear()
    times = _times(run, cfg.bench.repeats, env.device)
    env.close()
    return times


def _ppo_times(cfg: Config, n: int) -> dict[str, list[float]]:
    """One rsl-rl iteration per repeat, split into env steps, the policy's inference (the actor: its forward pass
    and the action sample), the value estimates (the critic's forward pass), the rest of PPO's ``act`` (log-prob
    and bookkeeping), storage and the update."""
    from robonaldo.learn.train import RoboNaldoRunner, train_cfg_dict

    env = _make_env(cfg, n)
    with contextlib.redirect_stdout(io.StringIO()):
        runner = RoboNaldoRunner(env, train_cfg_dict(cfg), log_dir=None, device=cfg.device,
                                 update_threads=cfg.train.update_threads)
    parts = {"env_step": 0.0, "act": 0.0, "policy_inference": 0.0, "value_estimates": 0.0, "storage": 0.0,
             "update": 0.0}
    acting = [False]

    def timed(name, fn, only_in_act=False):
        def wrapper(*a, **kw):
            if only_in_act and not acting[0]:
                return fn(*a, **kw)
            _sync(env.device)
            t0 = time.perf_counter()
            out = fn(*a, **kw)
            _sync(env.device)
            parts[name] += time.perf_counter() - t0
            return out
        return wrapper

    def act(fn):
        def wrapper(*a, **kw):
            acting[0] = True
            try:
                return fn(*a, **kw)
            finally:
                acting[0] = False
        return wrapper

    env.step = timed("env_step", env.step)
    runner.alg.actor.forward = timed("policy_inference", runner.alg.actor.forward, only_in_act=True)
    runner.alg.critic.forward = timed("value_estimates", runner.alg.critic.forward, only_in_act=True)
    runner.alg.act = timed("act", act(runner.alg.act))
    runner.alg.process_env_step = timed("storage", runner.alg.process_env_step)
    runner.alg.update = timed("update", runner.alg.update)
    out: dict[str, list[float]] = {k: [] for k in ("iteration", *parts)}
    with contextlib.redirect_stdout(io.StringIO()):
        runner.learn(1)
        for _ in range(cfg.bench.repeats):
            for k in parts:
                parts[k] = 0.0
            _sync(env.device)
            t0 = time.perf_counter()
            runner.learn(1)
            _sync(env.device)
            out["iteration"].append(time.perf_counter() - t0)
            for k, v in parts.items():
                out[k].append(v)
    out["act_rest"] = [a - p - v for a, p, v in zip(out.pop("act"), out["policy_inference"], out["value_estimates"])]
    env.close()
    return out


@contextlib.contextmanager
def _busy_core():
    """Another process spinning on one core for the duration."""
    p = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.2)
        yield
    finally:
        p.kill()
        p.wait()


# Thread policies of the contended row: overrides and the OpenMP wait environment (libgomp's default spin of 300,000
# or robonaldo's short one, robonaldo.core.threads); "cores" is this machine's core count.
CONTEND_POLICIES = {"cores, long spin (before)": ({"sim.nthread": "cores", "train.update_threads": "cores"}, {}),
                    "auto, short spin (default)": ({}, SHORT_SPIN),
                    "1 thread, short spin": ({"sim.nthread": "1", "train.update_threads": "1"}, SHORT_SPIN)}
CONTEND_TARGET = 0.8   # contended throughput >= 0.8 x idle / (K + 1): at least 80 % of a fair share
# torch is imported first, so OpenMP reads the wait settings of the process's environment (robonaldo sets its
# short spin only where nothing is set); contend: step the environment until killed; measure: print env and PPO throughput
_WORKER = ("import json, sys; import torch; from robonaldo.cli.compose import compose_config; "
           "from robonaldo.cli import bench; cfg = compose_config(sys.argv[2:]); "
           "print(json.dumps(bench.contend_worker(cfg, sys.argv[1])), flush=True)")


def contend_worker(cfg: Config, mode: str) -> dict:
    """In a subprocess of the contended row: ``contend`` steps the environment (zero actions) until killed;
    ``measure`` returns env-step and PPO-iteration throughput (medians of ``bench.repeats``) and its threads."""
    from robonaldo.core import threads

    n = cfg.bench.num_envs
    if mode == "contend":
        env = _make_env(cfg, n)
        actions = torch.zeros(n, env.num_actions)
        with torch.inference_mode():
            while True:
                env.step(actions)
    env_times = _env_times(cfg, n, cfg.bench.steps)
    ppo = _ppo_times(cfg, n)
    return {"env_steps_per_s": n * cfg.bench.steps / statistics.median(env_times),
            "ppo_steps_per_s": n * cfg.method.ppo.num_steps_per_env / statistics.median(ppo["iteration"]),
            "rollout_threads": thread_count(cfg.sim.nthread), "update_threads": thread_count(cfg.train.update_threads),
            "free_cores": threads.free_cores()}


def _worker(cfg: Config, mode: str, overrides: dict, wait: dict) -> subprocess.Popen:
    import os

    from robonaldo.core import threads

    env = {**{k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}, **wait}
    args = [f"{k}={str(threads.cores()) if v == 'cores' else v}" for k, v in overrides.items()]
    base = [f"seed={cfg.seed}", f"motion={cfg.motion.name}", f"bench.num_envs={cfg.bench.num_envs}",
            f"bench.steps={cfg.bench.steps}", f"bench.repeats={cfg.bench.repeats}", "logger=none",
            f"method.ppo.num_steps_per_env={cfg.method.ppo.num_steps_per_env}"]
    return subprocess.Popen([sys.executable, "-c", _WORKER, mode, *base, *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _measured(proc: subprocess.Popen) -> dict:
    import json

    out, err = proc.communicate(timeout=1800)
    if proc.returncode != 0:
        raise RuntimeError(f"bench worker failed: {err[-800:]}")
    return json.loads(out.strip().splitlines()[-1])


def _contended(cfg: Config, ks: list[int]) -> list[dict]:
    """Env-step and PPO-iteration throughput of each thread policy alone and beside K processes stepping the same
    environment with the same policy, against a fair share idle / (K + 1)."""
    rows = []
    for policy, (overrides, wait) in CONTEND_POLICIES.items():
        idle = _measured(_worker(cfg, "measure", overrides, wait))
        for k in ks:
            others = [_worker(cfg, "contend", overrides, wait) for _ in range(k)]
            try:
                time.sleep(8.0)   # they build their worlds and start stepping
                busy = _measured(_worker(cfg, "measure", overrides, wait))
            finally:
                for p in others:
                    p.kill()
                    p.wait()
            row = {"policy": policy, "K": k, "idle": idle, "contended": busy}
            for what in ("env_steps_per_s", "ppo_steps_per_s"):
                row[f"{what}_fair_share_ratio"] = busy[what] / (idle[what] / (k + 1))
            row["met"] = all(row[f"{w}_fair_share_ratio"] >= CONTEND_TARGET for w in ("env_steps_per_s", "ppo_steps_per_s"))
            rows.append(row)
    return rows


def _rss_per_world(cfg: Config, sizes=(64, 512)) -> dict:
    """Peak resident memory of a fresh process that builds the environment and steps it, at two world counts;
    the slope is the memory per world."""
    code = ("import re, sys, torch; from robonaldo.cli.compose import compose_config; from robonaldo.task.env import SoccerEnv; "
            "cfg = compose_config(sys.argv[2:]); env = SoccerEnv(cfg, num_envs=int(sys.argv[1])); "
            "[env.step(torch.zeros(env.num_envs, env.num_actions)) for _ in range(5)]; "
            "print(re.search(r'VmHWM:\\s+(\\d+)', open('/proc/self/status').read()).group(1))")
    overrides = [f"seed={cfg.seed}", f"motion={cfg.motion.name}"]
    rss = {}
    for n in sizes:
        r = subprocess.run([sys.executable, "-c", code, str(n), *overrides], capture_output=True, text=True,
                           timeout=600)
        if r.returncode != 0:
            return {"error": r.stderr[-500:]}
        rss[n] = int(r.stdout.strip().splitlines()[-1]) / 1024.0  # MiB: the process's own peak (VmHWM, KiB)
    lo, hi = sizes
    return {"rss_mib": rss, "mib_per_world": (rss[hi] - rss[lo]) / (hi - lo)}


def _gpu_memory(device: str) -> dict:
    """Peak GPU memory of this process: torch's allocator and, for MuJoCo Warp, Warp's memory pool (MiB)."""
    out = {"torch_peak_mib": torch.cuda.max_memory_allocated(device) / 2**20}
    try:
        import warp as wp

        out["warp_pool_peak_mib"] = wp.get_mempool_used_mem_high(device) / 2**20
    except (ImportError, RuntimeError):
        pass
    out["total_peak_mib"] = sum(out.values())
    return out


def _scaling(cfg: Config) -> list[dict]:
    b, out = cfg.bench, []
    for n in b.scaling_worlds:
        for nthread in b.scaling_threads:
            for tthreads in b.scaling_threads:
                c = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, nthread=nthread, torch_threads=tthreads))
                steps = max(5, b.steps * 256 // (4 * n))
                times = _env_times(c, n, steps)
                out.append({"num_envs": n, "rollout_threads": nthread, "torch_threads": tthreads,
                            **_row(times, n * steps, cfg.sim.decimation)})
    torch.set_num_threads(thread_count(cfg.sim.torch_threads))
    return out


def run_bench(cfg: Config, run_dir: Path | None = None) -> dict:
    n, steps, k = cfg.bench.num_envs, cfg.bench.steps, cfg.sim.decimation
    rows: dict[str, dict] = {}

    def layers(suffix: str = "") -> None:
        for name, times in _raw_and_backend(cfg, n, steps).items():
            rows[name + suffix] = _row(times, n * steps, k)
        backend_time: list[float] = []
        env_times = _env_times(cfg, n, steps, backend_time)
        rows["env_step" + suffix] = _row(env_times, n * steps, k)
        # the env's own physics (its robots fall and reset; the backend_step row's stand): its share of the step
        rows["env_step" + suffix]["backend_share"] = (statistics.median(p / t for p, t in zip(backend_time, env_times))
                                                      if backend_time else math.nan)

    layers()
    ppo = _ppo_times(cfg, n)
    it_steps = n * cfg.method.ppo.num_steps_per_env
    rows["ppo_iteration"] = _row(ppo["iteration"], it_steps, k)
    med_it = statistics.median(ppo["iteration"])
    breakdown = {part: {"seconds": statistics.median(v), "share_of_iteration": statistics.median(v) / med_it}
                 for part, v in ppo.items() if part != "iteration"}
    if cfg.bench.busy:
        with _busy_core():
            layers(" (busy core)")
    raw = rows["raw_rollout"]["env_steps_per_s"]
    for name, r in rows.items():
        base = rows["raw_rollout" + (" (busy core)" if name.endswith("(busy core)") else "")]["env_steps_per_s"]
        r["ratio_to_raw"] = r["env_steps_per_s"] / base
    share = breakdown["policy_inference"]["share_of_iteration"]
    act = share + breakdown["value_estimates"]["share_of_iteration"] + breakdown["act_rest"]["share_of_iteration"]
    ratios = {"backend_step / raw_rollout": rows["backend_step"]["env_steps_per_s"] / raw,
              "env_step / backend_step (its own backend calls)": rows["env_step"]["backend_share"],
              "policy inference / ppo_iteration": share,
              "PPO act (policy + values + bookkeeping) / ppo_iteration": act,
              "env_step / backend_step row (another workload: standing robots, no resets)":
                  rows["env_step"]["env_steps_per_s"] / rows["backend_step"]["env_steps_per_s"]}
    if "physics_only" in rows:
        ratios["env_step / physics_only"] = rows["env_step"]["env_steps_per_s"] / rows["physics_only"]["env_steps_per_s"]
    if cfg.bench.busy:
        ratios["backend_step / raw_rollout (busy core)"] = (rows["backend_step (busy core)"]["env_steps_per_s"]
                                                           / rows["raw_rollout (busy core)"]["env_steps_per_s"])
        ratios["env_step / backend_step (its own backend calls, busy core)"] = \
            rows["env_step (busy core)"]["backend_share"]
    targets = {name: {"value": ratios[name], "target": f"{op} {bound}", "met": bool(ratios[name] >= bound
                                                                              if op == ">=" else ratios[name] <= bound)}
               for name, (op, bound) in TARGETS.items() if name in ratios and ratios[name] == ratios[name]}
    result = {"num_envs": n, "steps": steps, "decimation": k, "backend": cfg.sim.backend, "device": cfg.device,
              "nthread": thread_count(cfg.sim.nthread),
              "torch_threads": torch.get_num_threads(), "repeats": cfg.bench.repeats, "timestep": cfg.sim.timestep,
              "solver": cfg.sim.solver, "mujoco": mujoco.__version__, "torch": torch.__version__, "rows": rows,
              "ppo_breakdown": breakdown, "ratios": ratios, "targets": targets,
              "note": "medians over repeats (min/max beside); backend_step includes one reset of all worlds per "
                      "repeat; env_step is SoccerEnv.step with zero actions, its backend share the time in its own "
                      "backend calls (step and resets) over its time; ppo_iteration is one rsl-rl iteration "
                      "(num_steps_per_env steps with inference, then the update); ratio_to_raw is throughput "
                      "relative to raw rollout measured in the same run"}
    if cfg.bench.contend:
        result["contended"] = _contended(cfg, list(range(1, cfg.bench.contend + 1)))
    if cfg.bench.scaling:
        result["scaling"] = _scaling(cfg)
    if cfg.bench.memory:
        result["memory"] = _rss_per_world(cfg)
    if torch.device(cfg.device).type == "cuda":
        result["gpu_memory"] = _gpu_memory(cfg.device)
    _print(result)
    if run_dir is not None:
        print(f"wrote {jsonio.write(Path(run_dir) / 'bench.json', result)}")
    return result


def _print(result: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console()
    t = Table(title=f"robonaldo bench ({result['backend']} on {result['device']}): {result['num_envs']} worlds x "
                    f"{result['steps']} control steps (decimation "
                    f"{result['decimation']}, {result['nthread']} rollout threads, {result['torch_threads']} torch "
                    f"threads, median of {result['repeats']})")
    for col in ("layer", "seconds (min-max)", "env steps/s", "ratio to raw"):
        t.add_column(col, justify="right")
    for name, r in result["rows"].items():
        t.add_row(name, f"{r['seconds']:.3f} ({r['seconds_min']:.3f}-{r['seconds_max']:.3f})",
                  f"{r['env_steps_per_s']:,.0f}", f"{r['ratio_to_raw']:.3f}")
    con.print(t)
    b = Table(title="one PPO iteration")
    b.add_column("part")
    b.add_column("seconds", justify="right")
    b.add_column("share", justify="right")
    for part, v in result["ppo_breakdown"].items():
        b.add_row(part, f"{v['seconds']:.3f}", f"{100 * v['share_of_iteration']:.1f}%")
    con.print(b)
    for k, v in result["ratios"].items():
        t = result["targets"].get(k)
        con.print(f"{k}: {v:.3f}" + (f"  (target {t['target']}: {'met' if t['met'] else 'NOT met'})" if t else ""),
                  soft_wrap=True)   # one line each, whatever the terminal's width (greppable in logs)
    if "contended" in result:
        c = Table(title=f"contended: K other processes stepping the same env; x fair = contended / (own idle / (K+1)), "
                        f"target >= {CONTEND_TARGET}")
        for col in ("policy", "K", "threads", "env idle", "env K", "x fair", "PPO idle", "PPO K", "x fair", "met"):
            c.add_column(col, justify="left" if col == "policy" else "right")
        for r in result["contended"]:
            i, b = r["idle"], r["contended"]
            c.add_row(r["policy"], str(r["K"]), f"{i['rollout_threads']}+{i['update_threads']} / "
                      f"{b['rollout_threads']}+{b['update_threads']}", f"{i['env_steps_per_s']:,.0f}",
                      f"{b['env_steps_per_s']:,.0f}", f"{r['env_steps_per_s_fair_share_ratio']:.2f}",
                      f"{i['ppo_steps_per_s']:,.0f}", f"{b['ppo_steps_per_s']:,.0f}",
                      f"{r['ppo_steps_per_s_fair_share_ratio']:.2f}", "yes" if r["met"] else "NO")
        Console(width=max(con.width, 120)).print(c)
        con.print("threads: rollout+update, idle / contended; env and PPO columns in env steps/s", soft_wrap=True)
    if "scaling" in result:
        s = Table(title="env_step scaling")
        for col in ("worlds", "rollout threads", "torch threads", "env steps/s (min-max)"):
            s.add_column(col, justify="right")
        for r in result["scaling"]:
            s.add_row(str(r["num_envs"]), str(r["rollout_threads"]), str(r["torch_threads"]),
                      f"{r['env_steps_per_s']:,.0f} ({r['env_steps_per_s_min']:,.0f}-{r['env_steps_per_s_max']:,.0f})")
        con.print(s)
    if "gpu_memory" in result:
        con.print("GPU memory (peak): " + ", ".join(f"{k} {v:,.0f}" for k, v in result["gpu_memory"].items()))
    if "memory" in result and "mib_per_world" in result["memory"]:
        m = result["memory"]
        con.print(f"resident memory: {m['rss_mib']} MiB -> {m['mib_per_world']:.3f} MiB per world")
