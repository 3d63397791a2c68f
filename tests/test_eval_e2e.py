"""Tiny trained checkpoints evaluated in both regimes, swept over seeds with --multirun (basic and joblib
launchers), then turned into a report that places each result by its checkpoint's lineage."""

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from robonaldo.cli.commands import app

runner = CliRunner()
TINY = ["env.num_envs=4", "method.ppo.num_steps_per_env=4", "train.max_iterations=1", "logger=tensorboard",
        "sim.nthread=2"]


def strict_json(text: str):
    def reject(name):
        raise ValueError(f"{name} is not JSON")

    return json.loads(text, parse_constant=reject)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("e2e")


def _train(workdir, *args):
    mp = pytest.MonkeyPatch()
    mp.chdir(workdir)
    r = runner.invoke(app, ["train", *args, *TINY])
    mp.undo()
    assert r.exit_code == 0, r.output
    runs = [json.loads(p.read_text()) for p in (workdir / "outputs" / "train").rglob("run.json")]
    return max(runs, key=lambda x: x["created"])


@pytest.fixture(scope="module")
def stage1(workdir):
    rec = _train(workdir, "stage=1")
    return rec, next((workdir / "outputs" / "train" / rec["run"]).glob("model_*.pt"))


@pytest.fixture(scope="module")
def checkpoint(stage1):
    return stage1[1]


@pytest.fixture(scope="module")
def regime_evals(workdir, checkpoint):
    """The checkpoint evaluated in both regimes, once per worker: each test that reads them asks for them, so they
    are there whichever xdist worker runs it."""
    with pytest.MonkeyPatch.context() as mp:   # undone even when an eval fails
        mp.chdir(workdir)
        for regime in ("free_kick", "moving"):
            r = runner.invoke(app, ["eval", f"checkpoint={checkpoint}", f"regime={regime}", "eval.episodes=6",
                                    "env.num_envs=3", "sim.nthread=2", f"hydra.run.dir=outputs/eval/regimes/{regime}"])
            assert r.exit_code == 0, r.output
    return sorted((workdir / "outputs" / "eval" / "regimes").glob("*/summary.json"))


@pytest.fixture(scope="module")
def sweep_evals(workdir, checkpoint):
    """Four more free-kick evals of the checkpoint, swept over seeds by the basic and the joblib launcher."""
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(workdir)
        r = runner.invoke(app, ["eval", "-m", "seed=0,1", f"checkpoint={checkpoint}", "eval.episodes=4",
                                "env.num_envs=2", "sim.nthread=2", "hydra.sweep.dir=outputs/eval/sweeps/basic"])
        assert r.exit_code == 0, r.output
        r = runner.invoke(app, ["eval", "-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "seed=2,3",
                                f"checkpoint={checkpoint}", "eval.episodes=4", "env.num_envs=2", "sim.nthread=1",
                                "hydra.sweep.dir=outputs/eval/sweeps/joblib"])
        assert r.exit_code == 0, r.output
    return sorted((workdir / "outputs" / "eval" / "sweeps").glob("*"))


def test_eval_both_regimes_writes_parquet_and_summary(stage1, regime_evals):
    assert len(regime_evals) == 2
    for s in regime_evals:
        summary = strict_json(s.read_text())  # NaN (no ball direction) is written as null
        assert summary["episodes"] == 6 and summary["stage"] == 1
        assert summary["lineage"]["chain"] == stage1[0]["chain"]  # what the checkpoint is, from the root
        assert summary["training"]["device"] == "CPU" and len(summary["training"]["machines"]) == 1   # trained here
        # TINY's rollout length and networks are not the paper's; its worlds and threads are compute, not counted
        assert summary["training"]["deviations"]["method.ppo.num_steps_per_env"] == {"value": 4, "default": 24,
                                                                                    "pieces": [1]}
        assert "env.num_envs" not in summary["training"]["deviations"]
        assert summary["training"]["deviations_unrecorded_pieces"] == []
        assert summary["training"]["earlier_stages"] == []   # Stage 1: no stage before it
        df = pd.read_parquet(s.parent / "episodes.parquet")
        assert len(df) == 6 and {"shot_error", "failure", "target_y", "cross_y", "direction_cos"} <= set(df)
        assert 0 <= summary["contact"] <= 100 and summary["shot_error"] > 0
        # every step measures the kick foot's gap to the ball, so each episode has a finite closest one
        assert np.isfinite(df.kick_gap).all() and (df.kick_gap >= 0).all() and (df.kick_gap_drift >= 0).all()
        assert summary["missed_balls"]["episodes"] == int((~df.contact).sum())


def test_eval_sweeps(sweep_evals):
    assert len(sweep_evals) == 2 and all(len(list(s.glob("*/summary.json"))) == 2 for s in sweep_evals)


def test_report_pools_eval_seeds_of_one_checkpoint(workdir, regime_evals, sweep_evals, monkeypatch):
    monkeypatch.chdir(workdir)
    r = runner.invoke(app, ["report", str(workdir / "outputs" / "eval"), "--out", str(workdir / "rep")])
    assert r.exit_code == 0, r.output
    assert "stage1_free_kick" in r.output
    assert "fits no Table 1 row (heatmaps and CSV only): S1 / moving" in r.output  # stage 1 has no moving row
    assert (workdir / "rep" / "heatmaps_unmatched_S1_moving.png").exists()
    tex = (workdir / "rep" / "table1.tex").read_text()
    # 5 free-kick evals of one checkpoint: pooled into one sample, one training seed
    # a row trained far below the paper's scale carries a dagger and its env steps in the caption
    # and TINY's rollout length, not the paper's, a double dagger and the value in the caption
    assert r"\quad Stage~1 motion tracking$^\dagger$$^\ddagger$$^\S$ & Free-kick & {\boldmath $" in tex
    assert r"$^\S$ Trained on a reference motion other than the paper's (right\_kick): synth\_kick (" in tex
    assert r"Trained or evaluated with values other than the packaged config's (the paper's): " \
           r"method.ppo.num\_steps\_per\_env=4 " \
           r"(conf: 24) (Stage 1 motion tracking)" in tex
    assert "Trained below the paper's scale, not comparable with its rows: " in tex and " env steps on a CPU, " in tex
    assert "(Stage 1 motion tracking)" in tex
    line = next(x for x in tex.splitlines() if x.startswith(r"\quad Stage~1 motion tracking"))
    assert line.rstrip(" \\").endswith("& 1")
    assert "std over training seeds" in tex
    rep = strict_json((workdir / "rep" / "report.json").read_text())
    assert rep["n_training_seeds"]["stage1_free_kick"] == 1


def test_eval_by_experiment_uses_the_lineage(workdir, stage1, monkeypatch):
    monkeypatch.chdir(workdir)
    r = runner.invoke(app, ["eval", "experiment=stage1_free_kick", "eval.episodes=2", "env.num_envs=2",
                            "sim.nthread=2"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["eval", "experiment=stage2_free_kick", "eval.episodes=2", "env.num_envs=2"])
    assert r.exit_code == 1 and "needs a run of seed 0" in r.output and "train it or pass checkpoint" in r.output


def test_stage2_from_scratch_lands_in_stage0_to_2(workdir, monkeypatch):
    rec = _train(workdir, "stage=2", "stage.init_from_stage=null")
    monkeypatch.chdir(workdir)
    r = runner.invoke(app, ["eval", f"checkpoint={rec['run']}", "eval.episodes=3", "env.num_envs=3",
                            "sim.nthread=2", "hydra.run.dir=outputs/eval_scratch/run"])
    assert r.exit_code == 0, r.output
    summary = strict_json((workdir / "outputs" / "eval_scratch" / "run" / "summary.json").read_text())
    assert [c["stage"] for c in summary["lineage"]["chain"]] == [2]
    # no stage= given: conf/'s terminations to compare with are Stage 2's, the checkpoint's own
    assert summary["stage"] == 2 and summary["terminations"]["other_than_conf"] == [], summary["terminations"]
    assert "other than conf" not in r.output
    r = runner.invoke(app, ["report", str(workdir / "outputs" / "eval_scratch"), "--out", str(workdir / "rep0")])
    assert r.exit_code == 0, r.output
    rep = strict_json((workdir / "rep0" / "report.json").read_text())
    assert rep["rows_with_results"] == ["stage0_to_2"] and rep["unmatched"] == []
    tex = (workdir / "rep0" / "table1.tex").read_text()
    assert next(x for x in tex.splitlines() if x.startswith(r"\quad \textbf{\method{} stage~2}")).count("--") >= 6


def test_eval_errors(workdir, monkeypatch):
    monkeypatch.chdir(workdir)
    r = runner.invoke(app, ["eval"])
    assert r.exit_code == 1 and "pass checkpoint=PATH" in r.output
    r = runner.invoke(app, ["eval", "experiment=stage3_moving"])
    assert r.exit_code == 1 and "trained as S1 -> S2 -> S3; none under" in r.output
    r = runner.invoke(app, ["eval", "experiment=amp_free_kick"])
    assert r.exit_code == 1 and "trained as S2 (amp); none under" in r.output
    r = runner.invoke(app, ["eval", "experiment=stage2_free_kick", "regime=moving"])
    assert r.exit_code == 1 and "is evaluated in regime free_kick" in r.output
    r = runner.invoke(app, ["eval", "checkpoint=/nope.pt"])
    assert r.exit_code == 1 and "does not exist" in r.output


def test_a_killed_eval_resumes_and_gives_the_uninterrupted_summary(tmp_path, monkeypatch):
    """Batches are written as they end; a run killed after its first batch continues with resume=true and the
    summary equals that of an uninterrupted run (CPU, same seed)."""
    import json

    import robonaldo.results.evaluation as ev

    monkeypatch.chdir(tmp_path)
    tiny = ["env.num_envs=4", "method.ppo.num_steps_per_env=4", "train.max_iterations=1", "logger=tensorboard",
            "sim.nthread=2", "method.ppo.actor_hidden_dims=[32]", "method.ppo.critic_hidden_dims=[32]"]
    assert runner.invoke(app, ["train", "stage=1", *tiny]).exit_code == 0
    ckpt = sorted((tmp_path / "outputs" / "train").glob("*/*/model_*.pt"))[-1]
    args = ["eval", f"checkpoint={ckpt}", "eval.episodes=10", "env.num_envs=4", "sim.nthread=2"]   # its networks: the checkpoint's
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    full = sorted((tmp_path / "outputs" / "eval").glob("*/*/summary.json"))[-1]

    batch = ev.first_episodes
    calls = []

    def killed_after_one(*a, **kw):
        if calls:
            raise KeyboardInterrupt  # the kill, after the first batch was written
        calls.append(1)
        return batch(*a, **kw)

    monkeypatch.setattr(ev, "first_episodes", killed_after_one)
    r = runner.invoke(app, args)
    assert r.exit_code != 0
    monkeypatch.setattr(ev, "first_episodes", batch)
    r = runner.invoke(app, [*args, "resume=true"])
    assert r.exit_code == 0, r.output
    assert "after 1 finished batches" in r.output
    resumed = sorted((tmp_path / "outputs" / "eval").glob("*/*/summary.json"))[-1]
    a, b = json.loads(full.read_text()), json.loads(resumed.read_text())
    assert a["episodes"] == b["episodes"] == 10
    assert {k: v for k, v in a.items() if k != "checkpoint"} == {k: v for k, v in b.items() if k != "checkpoint"}


def test_stage3_rows_train_evaluate_and_report_by_lineage(tmp_path, monkeypatch):
    """A pipeline check, not a result: S1 -> S2 -> S3 and S3 (no_planner) trained tiny, evaluated through their
    Table-1 rows (the planner drives the Stage-3 policy), then reported into those rows."""
    small = ("method.ppo.actor_hidden_dims=[32]", "method.ppo.critic_hidden_dims=[32]", "env.num_envs=2")
    _train(tmp_path, "stage=1", *small)
    _train(tmp_path, "stage=2", *small)
    s3 = _train(tmp_path, "stage=3", *small)
    assert [c["stage"] for c in s3["chain"]] == [1, 2, 3]
    _train(tmp_path, "stage=3", "ablation=no_planner", *small)
    monkeypatch.chdir(tmp_path)
    for row in ("stage3_moving", "stage2_to_3_no_planner"):
        r = runner.invoke(app, ["eval", f"experiment={row}", "eval.episodes=2", "env.num_envs=2", "sim.nthread=2"])
        assert r.exit_code == 0, r.output
    summaries = {strict_json(p.read_text())["lineage"]["chain"][-1]["ablation"]: strict_json(p.read_text())
                 for p in (tmp_path / "outputs" / "eval").rglob("summary.json")}
    assert summaries["none"]["controller"] == "heuristic" and summaries["no_planner"]["controller"] is None
    r = runner.invoke(app, ["report", str(tmp_path / "outputs" / "eval"), "--out", str(tmp_path / "rep")])
    assert r.exit_code == 0, r.output
    rep = strict_json((tmp_path / "rep" / "report.json").read_text())
    assert rep["rows_with_results"] == ["stage3_moving", "stage2_to_3_no_planner"] and rep["unmatched"] == []
    assert (tmp_path / "rep" / "heatmaps_paper.png").exists()


def test_the_rows_alive_rule_picks_the_terminations_of_evaluation(workdir, checkpoint, monkeypatch):
    """experiment.alive=fall swaps the stage's tracking terminations for the fall rule (eval.fall_terminations):
    the untrained policy drifts from the reference long before its anchor falls, so its episodes last longer."""
    from robonaldo.cli.compose import compose_config

    monkeypatch.chdir(workdir)
    cfg = compose_config([])
    lengths = {}
    for rule in ("terminations", "fall"):
        r = runner.invoke(app, ["eval", f"checkpoint={checkpoint}", f"experiment.alive={rule}", "eval.episodes=4",
                                "env.num_envs=4", "sim.nthread=2", f"hydra.run.dir=outputs/eval/alive_{rule}"])
        assert r.exit_code == 0, r.output
        summary = strict_json((workdir / "outputs" / "eval" / f"alive_{rule}" / "summary.json").read_text())
        assert summary["alive_rule"] == rule
        df = pd.read_parquet(workdir / "outputs" / "eval" / f"alive_{rule}" / "episodes.parquet")
        lengths[rule] = df["length_steps"]
        # each ended episode names the rule's term that ended it; the summary counts them
        terms = set(cfg.termination if rule == "terminations" else cfg.eval.fall_terminations) | {"instability"}
        ended = df.ended_by[~df.alive]
        assert set(ended) <= terms and (df.ended_by[df.alive] == "").all(), (rule, df.ended_by.tolist())
        assert summary["ended_by"] == ended.value_counts().to_dict() and sum(summary["ended_by"].values()) == len(ended)
    assert lengths["fall"].mean() > lengths["terminations"].mean()
    r = runner.invoke(app, ["eval", f"checkpoint={checkpoint}", "experiment.alive=sideways"])
    assert r.exit_code == 1 and "experiment.alive" in r.output and "fall" in r.output, r.output


def test_eval_terminations_judge_a_drift_trained_checkpoint_by_its_own_or_conf_terminations(tmp_path, monkeypatch):
    """A checkpoint trained with a termination not in the paper (train=cpu_long_drift: anchor_drift) ends its eval
    episodes by it unless eval.terminations=conf; summary.json records the terms, and report footnotes the row."""
    rec = _train(tmp_path, "stage=1", "train=cpu_long_drift", "termination.anchor_drift.params.threshold=0.05")
    ckpt = next((tmp_path / "outputs" / "train" / rec["run"]).glob("model_*.pt"))
    monkeypatch.chdir(tmp_path)
    judged = {}
    for how in ("checkpoint", "conf"):
        r = runner.invoke(app, ["eval", f"checkpoint={ckpt}", f"eval.terminations={how}", "eval.episodes=4",
                                "env.num_envs=4", "sim.nthread=2", f"hydra.run.dir=outputs/eval/{how}"])
        assert r.exit_code == 0, r.output
        summary = strict_json((tmp_path / "outputs" / "eval" / how / "summary.json").read_text())
        df = pd.read_parquet(tmp_path / "outputs" / "eval" / how / "episodes.parquet")
        judged[how] = summary["terminations"], set(df.ended_by[~df.alive])
        assert ("other than conf/'s: anchor_drift" in r.output) == (how == "checkpoint"), r.output
    (ckpt_terms, ckpt_ends), (conf_terms, conf_ends) = judged["checkpoint"], judged["conf"]
    assert ckpt_terms["from"] == "checkpoint" and ckpt_terms["other_than_conf"] == ["anchor_drift"]
    assert "anchor_drift" in ckpt_terms["terms"] and "anchor_drift" in ckpt_ends   # 5 cm: an untrained policy drifts
    assert conf_terms == {"from": "conf", "terms": sorted(set(ckpt_terms["terms"]) - {"anchor_drift"}),
                          "other_than_conf": []}
    assert "anchor_drift" not in conf_ends
    for how in ("checkpoint", "conf"):   # play ends its episodes as eval does
        r = runner.invoke(app, ["play", f"checkpoint={ckpt}", f"eval.terminations={how}", "play.size=[60,80]",
                                "env.episode_length_s=0.2", "play.worlds=2", "--video", "ep.gif",
                                f"hydra.run.dir=outputs/play/{how}"])
        assert r.exit_code == 0, r.output
        played = json.loads((tmp_path / "outputs" / "play" / how / "play.json").read_text())
        assert played["terminations"] == judged[how][0]["terms"], (how, played["terminations"])
    r = runner.invoke(app, ["eval", f"checkpoint={ckpt}", "eval.terminations=paper"])
    assert r.exit_code == 1 and "eval.terminations" in r.output and "conf" in r.output, r.output
    r = runner.invoke(app, ["report", str(tmp_path / "outputs" / "eval" / "checkpoint"), "--out", str(tmp_path / "rep")])
    assert r.exit_code == 0, r.output
    assert r"evaluated with terminations other than conf's: anchor\_drift" in (tmp_path / "rep" / "table1.tex").read_text()


def test_eval_reads_and_hashes_the_checkpoint_once(workdir, checkpoint, monkeypatch):
    """One home for loading a policy (robonaldo/learn/policy.py): the checkpoint is read once and hashed once."""
    import hashlib
    from pathlib import Path

    import torch

    from robonaldo.core import jsonio
    from robonaldo.lineage import runs

    monkeypatch.chdir(workdir)
    runs._READS.clear()
    loads, hashes, real_load, real_sha = [], [], torch.load, hashlib.sha256

    def counted_load(f, *a, **k):
        loads.append(f)
        return real_load(f, *a, **k)

    def counted_sha(*a, **k):
        hashes.append(len(a[0]) if a else 0)
        return real_sha(*a, **k)

    monkeypatch.setattr(torch, "load", counted_load)
    monkeypatch.setattr(hashlib, "sha256", counted_sha)
    real_of = jsonio.sha256_of

    def sha256_of(p):
        assert Path(p).resolve() != checkpoint.resolve(), f"hashed {p} again"
        return real_of(p)

    monkeypatch.setattr(jsonio, "sha256_of", sha256_of)
    r = runner.invoke(app, ["eval", f"checkpoint={checkpoint}", "eval.episodes=2", "env.num_envs=2", "sim.nthread=2"])
    assert r.exit_code == 0, r.output
    size = checkpoint.stat().st_size
    assert len(loads) == 1 and hashes.count(size) == 1, (loads, hashes)
