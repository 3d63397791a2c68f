"""A tiny trained checkpoint evaluated in both regimes, swept over seeds with --multirun (basic and joblib
launchers), then turned into a report."""

import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from robonaldo.cli import app

runner = CliRunner()
TINY = ["env.num_envs=4", "method.ppo.num_steps_per_env=4", "train.max_iterations=1", "logger=tensorboard",
        "sim.nthread=2"]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("e2e")


@pytest.fixture(scope="module")
def checkpoint(workdir):
    mp = pytest.MonkeyPatch()
    mp.chdir(workdir)
    r = runner.invoke(app, ["train", "stage=1", *TINY])
    mp.undo()
    assert r.exit_code == 0, r.output
    return next((workdir / "outputs" / "train").glob("*/*/model_*.pt"))


def test_eval_both_regimes_writes_parquet_and_summary(workdir, checkpoint, monkeypatch):
    monkeypatch.chdir(workdir)
    for regime in ("free_kick", "moving"):
        r = runner.invoke(app, ["eval", f"checkpoint={checkpoint}", f"regime={regime}", "eval.episodes=6",
                                "env.num_envs=3", "sim.nthread=2"])
        assert r.exit_code == 0, r.output
    summaries = sorted((workdir / "outputs" / "eval").glob("*/*/summary.json"))
    assert len(summaries) == 2
    for s in summaries:
        summary = json.loads(s.read_text())
        assert summary["episodes"] == 6 and summary["stage"] == 1
        df = pd.read_parquet(s.parent / "episodes.parquet")
        assert len(df) == 6 and {"shot_error", "failure", "target_y", "cross_y", "direction_cos"} <= set(df)
        assert 0 <= summary["contact"] <= 100 and summary["shot_error"] > 0


def test_eval_sweep_and_report(workdir, checkpoint, monkeypatch):
    monkeypatch.chdir(workdir)
    r = runner.invoke(app, ["eval", "-m", "seed=0,1", f"checkpoint={checkpoint}", "eval.episodes=4", "env.num_envs=2",
                            "sim.nthread=2"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["eval", "-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "seed=2,3",
                            f"checkpoint={checkpoint}", "eval.episodes=4", "env.num_envs=2", "sim.nthread=1"])
    assert r.exit_code == 0, r.output
    sweeps = sorted((workdir / "multirun" / "eval").glob("*/*"))
    assert len(sweeps) == 2 and all(len(list(s.glob("*/summary.json"))) == 2 for s in sweeps)
    r = runner.invoke(app, ["report", str(workdir / "multirun" / "eval"), "--out", str(workdir / "rep")])
    assert r.exit_code == 0, r.output
    assert "stage1_free_kick" in r.output
    tex = (workdir / "rep" / "table1.tex").read_text()
    assert r"\quad Stage~1 motion tracking & Free-kick & {\boldmath $" in tex


def test_eval_errors(workdir, monkeypatch):
    monkeypatch.chdir(workdir)
    r = runner.invoke(app, ["eval"])
    assert r.exit_code == 1 and "pass checkpoint=PATH" in r.output
    r = runner.invoke(app, ["eval", "experiment=stage3_moving"])
    assert r.exit_code == 1 and "declared but missing" in r.output
    r = runner.invoke(app, ["eval", "checkpoint=/nope.pt"])
    assert r.exit_code == 1 and "does not exist" in r.output
