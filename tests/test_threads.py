"""The thread budget on a shared machine (robonaldo.core.threads): auto counts from the free cores and the launcher's
parallel jobs, the passive OpenMP wait, what --cfg job says, and the bench's contended row."""

import json
import os
import subprocess
import sys
import time

import pytest
from typer.testing import CliRunner

from robonaldo.core import threads
from robonaldo.cli.commands import app

runner = CliRunner()


@pytest.fixture
def free(monkeypatch):
    """Pretend ``n`` cores are free; restores one job afterwards."""
    def set_free(n: float):
        monkeypatch.setattr(threads, "free_cores", lambda: n)
    yield set_free
    threads.set_parallel_jobs(1)


def test_auto_is_the_free_cores_shared_among_the_parallel_jobs(free):
    free(2.0)
    assert threads.resolve(0) == 2 and threads.resolve(3) == 3
    threads.set_parallel_jobs(2)
    assert threads.resolve(0) == 1
    free(8.0)
    threads.set_parallel_jobs(3)
    assert threads.resolve(0) == 2
    free(0.2)   # a loaded machine: one thread, never none
    threads.set_parallel_jobs(1)
    assert threads.resolve(0) == 1


def test_launcher_jobs_reads_joblibs_n_jobs():
    joblib = "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher"
    assert threads.launcher_jobs({"_target_": joblib, "n_jobs": 3}) == 3
    assert threads.launcher_jobs({"_target_": joblib, "n_jobs": -1}) == threads.cores()   # joblib: one per core
    assert threads.launcher_jobs({"_target_": "hydra._internal.core_plugins.basic_launcher.BasicLauncher"}) == 1
    assert threads.launcher_jobs(None) == 1


def test_free_cores_sees_another_busy_process():
    """A spinning process lowers the free cores by at least half a core. Tried up to 3 times: beside other tests
    (pytest -n) the load moves between the two readings; a free_cores that ignores other processes fails all 3."""
    if not os.path.exists("/proc/stat") or os.nice(0) > 0:
        pytest.skip("needs /proc/stat and a process of normal priority")
    seen = []
    for _ in range(3):
        threads.free_cores.cache_clear()
        alone = threads.free_cores()
        if alone < 0.75:   # a loaded machine cannot show the 0.5-core drop
            seen.append((alone, None))
            continue
        spin = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        try:
            time.sleep(0.3)
            threads.free_cores.cache_clear()
            beside = threads.free_cores()
        finally:
            spin.kill()
            spin.wait()
            threads.free_cores.cache_clear()
        if beside <= alone - 0.5:
            return
        seen.append((alone, beside))
    if all(b is None for _, b in seen):
        pytest.skip(f"fewer than 0.75 cores free before each try ({seen}): the drop cannot be measured here")
    pytest.fail(f"free cores (alone, beside a spinner) in 3 tries: {seen}; expected a drop of 0.5 or more")


def test_robonaldo_sets_a_short_openmp_spin_before_torch():
    code = "import os, robonaldo, torch; print(os.environ.get('GOMP_SPINCOUNT'), os.environ.get('OMP_WAIT_POLICY'))"
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["10000", "None"]
    out = subprocess.run([sys.executable, "-c", code], env={**env, "OMP_WAIT_POLICY": "PASSIVE"}, capture_output=True,
                         text=True, check=True)
    assert out.stdout.split() == ["None", "PASSIVE"]   # an explicit setting wins


def test_cfg_job_says_how_the_threads_resolve_for_the_launchers_jobs(free):
    free(2.0)
    r = runner.invoke(app, ["train", "--cfg", "job", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2"])
    assert r.exit_code == 0, r.output
    line = r.output.strip().splitlines()[-1]
    assert "sim.nthread=auto -> 1" in line and "train.update_threads=auto -> 1" in line and "2 parallel jobs" in line
    r = runner.invoke(app, ["train", "--cfg", "job", "sim.nthread=3"])
    assert "sim.nthread=3," in r.output.strip().splitlines()[-1] and "auto -> 2" in r.output
    r = runner.invoke(app, ["train", "--cfg", "job", "-m", "seed=0,1"])
    assert r.exit_code == 1 and "cannot be combined with --multirun" in r.output and "Traceback" not in r.output


def test_bench_contended_row_measures_each_policy_beside_k_processes(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["bench", "bench.num_envs=4", "bench.steps=2", "bench.repeats=1", "bench.contend=1",
                            "sim.nthread=1", "method.ppo.num_steps_per_env=4", "hydra.run.dir=b"])
    assert r.exit_code == 0, r.output
    rows = json.loads((tmp_path / "b" / "bench.json").read_text())["contended"]
    from robonaldo.cli.bench import CONTEND_POLICIES, CONTEND_TARGET

    assert [(x["policy"], x["K"]) for x in rows] == [(p, 1) for p in CONTEND_POLICIES]
    for x in rows:
        for what in ("env_steps_per_s", "ppo_steps_per_s"):
            assert x[f"{what}_fair_share_ratio"] == pytest.approx(x["contended"][what] / (x["idle"][what] / 2))
        assert x["met"] == all(x[f"{w}_fair_share_ratio"] >= CONTEND_TARGET for w in ("env_steps_per_s",
                                                                                        "ppo_steps_per_s"))
    one = rows[-1]
    assert one["idle"]["rollout_threads"] == 1 and one["idle"]["update_threads"] == 1
    assert rows[0]["idle"]["rollout_threads"] == threads.cores()
    assert "x fair" in r.output
