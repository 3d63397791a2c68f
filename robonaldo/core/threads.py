"""CPU threads that pay their fair share on a shared machine.

A thread count of 0 in conf (``sim.nthread``, ``sim.torch_threads``, ``train.update_threads``) means *auto*: the
cores free when the process first asks (``/proc/stat`` sampled for ``SAMPLE_S``; other processes' load, not
this one's), divided among the jobs that a launcher runs side by side (Hydra's joblib ``n_jobs``: each of k jobs
on n free cores gets about n/k threads), and at least 1. A positive count is used as given.

Waiting threads do not keep spinning: ``robonaldo`` sets ``GOMP_SPINCOUNT=10000`` before torch is imported (unless
the environment sets it or ``OMP_WAIT_POLICY``), so torch's OpenMP pool spins for a few microseconds between
parallel regions and then sleeps, instead of libgomp's default of 300,000 spins that burn the cores another job
needs. ``OMP_WAIT_POLICY=PASSIVE`` (no spin at all) measured 1.37x slower PPO updates on an idle 2-core machine
(1.25 s against 0.91 s at 256 worlds); 10,000 spins measured as fast as the default. MuJoCo's rollout pool already
sleeps when idle.
"""

from __future__ import annotations

import functools
import os
import time
from pathlib import Path

SAMPLE_S = 0.25           # seconds of /proc/stat sampled for the cores other processes keep busy
SHORT_SPIN = {"GOMP_SPINCOUNT": "10000"}   # libgomp's wait before a thread sleeps (its default: 300,000 spins)
_jobs = [1]               # jobs run side by side by the launcher of this process (set_parallel_jobs)


def cores() -> int:
    """The cores this process may run on (its affinity mask, else all)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _cpu_ticks() -> tuple[int, int] | None:
    """(busy, total) jiffies of all CPUs, or None where /proc/stat is not there. Time of niced processes counts as
    free for a process of normal priority (the scheduler gives it the core), as busy for a niced one."""
    try:
        fields = [int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except (OSError, ValueError):
        return None
    user, nice, system, idle, iowait, irq, softirq, steal = (fields + [0] * 8)[:8]
    busy = user + system + irq + softirq + steal + (nice if os.nice(0) > 0 else 0)
    return busy, sum(fields[:8])


def _own_ticks() -> int:
    t = os.times()
    return int(round((t.user + t.system) * os.sysconf("SC_CLK_TCK")))


@functools.lru_cache(maxsize=1)
def free_cores() -> float:
    """Cores not kept busy by other processes, measured once per process over ``SAMPLE_S`` (load average where
    /proc/stat is missing)."""
    n = cores()
    first, own = _cpu_ticks(), _own_ticks()
    if first is None:
        return max(0.0, n - os.getloadavg()[0]) if hasattr(os, "getloadavg") else float(n)
    time.sleep(SAMPLE_S)
    second, own2 = _cpu_ticks(), _own_ticks()
    busy, total = second[0] - first[0] - (own2 - own), second[1] - first[1]
    ncpu = os.cpu_count() or n
    busy_cores = ncpu * busy / total if total > 0 else 0.0
    return max(0.0, min(float(n), ncpu - busy_cores))


def set_parallel_jobs(k: int) -> None:
    """This process is one of ``k`` jobs run side by side (a launcher's n_jobs)."""
    _jobs[0] = max(1, int(k))


def parallel_jobs() -> int:
    return _jobs[0]


def budget() -> int:
    """Threads of an auto (0) setting: the free cores shared among the parallel jobs, at least 1."""
    return max(1, int(free_cores() + 0.5) // parallel_jobs())


def resolve(threads: int) -> int:
    """A thread count of conf: as given when positive, else ``budget()``."""
    return threads if threads > 0 else budget()


def describe(settings: dict[str, int], jobs: int | None = None, free: float | None = None) -> str:
    """One line on how the thread settings resolve here (``--cfg job``, the training's start)."""
    jobs = parallel_jobs() if jobs is None else jobs
    free = free_cores() if free is None else free
    auto = max(1, int(free + 0.5) // jobs)
    parts = ", ".join(f"{k}={v if v > 0 else f'auto -> {auto}'}" for k, v in settings.items())
    return (f"threads: {parts} ({free:.1f} of {cores()} cores free, {jobs} parallel job{'s' * (jobs > 1)}; "
            f"{wait_policy()})")


def wait_policy() -> str:
    """The OpenMP wait settings of this process's environment."""
    return ", ".join(f"{k}={os.environ[k]}" for k in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT") if k in os.environ) or \
        "OpenMP wait: libgomp's default"


def set_openmp_wait() -> None:
    """``SHORT_SPIN``, unless the environment sets ``OMP_WAIT_POLICY`` or ``GOMP_SPINCOUNT``: call before torch is
    imported (OpenMP reads it then)."""
    if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
        os.environ.update(SHORT_SPIN)


def describe_config(cfg, jobs: int | None = None) -> str:
    """``describe`` of a config's three thread settings."""
    return describe({"sim.nthread": cfg.sim.nthread, "sim.torch_threads": cfg.sim.torch_threads,
                     "train.update_threads": cfg.train.update_threads}, jobs)


def launcher_jobs(launcher: dict | None) -> int:
    """Jobs a Hydra launcher runs side by side: joblib's ``n_jobs`` (-1 or less: one per core, as joblib counts
    them), else 1 (the basic launcher runs them one by one; submitit gives each job its own resources)."""
    if not launcher or "joblib" not in str(launcher.get("_target_", "")).lower():
        return 1
    n = int(launcher.get("n_jobs") or 1)
    return n if n > 0 else max(1, cores() + 1 + n)
