"""robonaldo reproduce: the Table-1 job graph (shared parents, budgets), its dry run, the job configs, what lineage
says is done, and a tiny plan launched with submitit's local executor, then continued without redoing its jobs."""

import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from robonaldo.lineage import runs
from robonaldo.cli.commands import app
from robonaldo.cli.compose import compose_config, config_groups
from robonaldo.cli.reproduce import ReproduceError, TrainJob, job_file, make_plan as plan_of, train_status


def make_plan(*args, **kwargs):
    return plan_of(compose_config, config_groups(), *args, **kwargs)

runner = CliRunner()
S1 = (1, "robonaldo", "none")


def test_plan_shares_parents_and_gives_one_step_baselines_their_budget():
    plan = make_plan(seeds=3)
    assert len(plan.rows) == 17 and len(plan.evals) == 51
    assert len(plan.train) == 48 and [len(level) for level in plan.levels()] == [21, 15, 12]
    for seed in range(3):   # one Stage 1 per seed, the parent of every row that starts with it
        stage1 = plan.train[(seed, (S1,))]
        assert stage1.rows == ["stage1_free_kick"]
        children = [j for j in plan.train.values() if j.parent == stage1.key]
        assert len(children) == 3   # S1 -> S2, S1 -> S3, S1 -> S2 (hdmi_reward)
    s2 = plan.train[(0, (S1, (2, "robonaldo", "none")))]
    assert s2.rows == ["stage2_free_kick", "stage2_zero_shot_moving"]
    assert plan.train[(0, ((2, "ppo", "none"),))].budget == 2 and plan.train[(0, ((3, "amp", "none"),))].budget == 3
    assert all(e.train in plan.train for e in plan.evals)
    assert all(j.parent is None or j.parent in plan.train for j in plan.train.values())
    # a root step starts from a random policy, a child from its parent (init_from at launch)
    assert "stage.init_from_stage=null" in plan.train[(0, ((2, "robonaldo", "none"),))].overrides()
    assert "stage.init_from_stage=null" not in s2.overrides()


def test_plan_refuses_bad_input():
    with pytest.raises(ReproduceError, match="table=appendix: known tables"):
        make_plan("appendix")
    with pytest.raises(ReproduceError, match=r"rows \['stage4'\] are not rows"):
        make_plan(rows=["stage4"])
    with pytest.raises(ReproduceError, match="at least one training seed"):
        make_plan(seeds=0)
    r = runner.invoke(app, ["reproduce", "--dry-run", "seeds=two"])
    assert r.exit_code == 2 and "a number of training seeds" in r.output


def test_dry_run_prints_the_job_graph_with_env_steps_and_times(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps({"num_envs": 256, "rows": {"ppo_iteration": {"env_steps_per_s": 2000.0},
                                                           "env_step": {"env_steps_per_s": 4000.0}}}))
    rows = ["stage1_free_kick", "ppo_free_kick", "stage2_free_kick"]
    r = runner.invoke(app, ["reproduce", "--dry-run", f"bench={bench}", "seeds=1", "train.max_iterations=10",
                            f"rows={','.join(rows)}"])
    assert r.exit_code == 0, r.output
    out = r.output
    assert "3 rows x 1 seeds -> 3 train jobs in 2 levels, 3 eval jobs" in out
    assert all(f"E {row} seed 0" in out for row in rows)
    # 10 it x 64 worlds x 24 steps = 15,360 env steps at 2,000/s ~ 8 s; PPO's free kick gets two stages' budget
    s1 = next(x for x in out.splitlines() if "T" in x and ": S1 from a random policy" in x)
    assert "15,360 env steps, ~8 s [new]" in s1
    ppo = next(x for x in out.splitlines() if "S2 (ppo) from a random policy" in x)
    assert "train.max_iterations=20" in ppo and "30,720 env steps, ~15 s" in ppo
    r = runner.invoke(app, ["reproduce", "--dry-run", "seeds=1", f"bench={tmp_path / 'nope.json'}"])
    assert r.exit_code == 1 and "not a bench.json" in r.output


def test_a_job_is_a_config_of_group_choices_and_values():
    text = job_file(["train=quick", "stage=2", "method=ppo", "seed=3", "stage.init_from_stage=null",
                     "method.ppo.actor_hidden_dims=[16]", "init_from=2026-12-15/10-00-00-000000/0"], config_groups())
    assert text.startswith("# @package _global_\n")
    cfg = yaml.safe_load(text)
    assert cfg["defaults"] == [{"override /train": "quick"}, {"override /stage": "2"}, {"override /method": "ppo"},
                               "_self_"]
    assert cfg["seed"] == 3 and cfg["stage"] == {"init_from_stage": None}
    assert cfg["method"] == {"ppo": {"actor_hidden_dims": [16]}} and cfg["init_from"].endswith("/0")


def _run(root: Path, rid: str, created: str, chain: list, iterations: int, scale=None) -> None:
    d = root / rid
    d.mkdir(parents=True)
    last = chain[-1]
    rec = {"run": rid, "created": created, "stage": last["stage"], "seed": 0, "method": last["method"],
           "ablation": last["ablation"], "motion": "synth_kick", "experiment": {"train": "robonaldo", "row": "none"},
           "parent": None, "resumed_from": None, "chain": chain,
           "scale": scale or {"name": "cpu", "num_envs": 64}}
    (d / "run.json").write_text(json.dumps(rec))
    runs.save_checkpoint({"infos": {"lineage": rec}}, d / f"model_{iterations - 1}.pt")


def test_done_resume_or_new_follows_the_lineage(tmp_path):
    cfg = compose_config(["train.max_iterations=5"])
    job = TrainJob((0, (S1,)), 0, (S1,))
    assert train_status(job, cfg, tmp_path) == ("new", None)
    _run(tmp_path, "q", "2025-12-31T00:00:00", [{"stage": 1, "method": "robonaldo", "ablation": "none", "seed": 0,
                                                 "run": "q"}], iterations=3, scale={"name": "paper", "num_envs": 4096})
    assert train_status(job, cfg, tmp_path) == ("new", None)   # a run of another scale is not this job's
    _run(tmp_path, "a", "2026-01-01T00:00:00", [{"stage": 1, "method": "robonaldo", "ablation": "none", "seed": 0,
                                                 "run": "a"}], iterations=3)
    status, run = train_status(job, cfg, tmp_path)
    assert status == "resume" and run.id == "a"
    # a Stage 2 of that chain is not a Stage 1; another method's Stage 1 is not this chain
    _run(tmp_path, "p", "2026-01-01T00:00:01", [{"stage": 1, "method": "paid", "ablation": "none", "seed": 0,
                                                 "run": "p"}], iterations=5)
    assert train_status(job, cfg, tmp_path)[0] == "resume"
    _run(tmp_path, "b", "2026-01-01T00:00:02", [{"stage": 1, "method": "robonaldo", "ablation": "none", "seed": 0,
                                                 "run": "a"}], iterations=5)   # resumes a, to the end
    status, run = train_status(job, cfg, tmp_path)
    assert status == "done" and run.id == "b"
    _run(tmp_path, "c", "2026-01-01T00:00:03", [{"stage": 1, "method": "robonaldo", "ablation": "none", "seed": 0,
                                                 "run": "c"}], iterations=5)   # a second training of the chain
    with pytest.raises(ReproduceError, match="2 trainings fit"):
        train_status(job, cfg, tmp_path)


def test_a_tiny_plan_runs_on_submitits_local_executor_and_continues_without_redoing(tmp_path, monkeypatch):
    """A pipeline check: Stage 1 trained and evaluated through submitit's local executor and reported; a second
    reproduce finds both jobs done by lineage and launches nothing."""
    from robonaldo.cli.reproduce import run

    monkeypatch.chdir(tmp_path)
    tiny = ["env.num_envs=2", "method.ppo.num_steps_per_env=4", "train.max_iterations=1", "logger=tensorboard",
            "sim.nthread=2", "eval.episodes=2", "method.ppo.actor_hidden_dims=[16]", "method.ppo.critic_hidden_dims=[16]"]
    plan = make_plan(rows=["stage1_free_kick"], seeds=1, overrides=tiny)
    report = run(plan, tmp_path / "rep", "submitit_local")
    assert report["rows_with_results"] == ["stage1_free_kick"]
    assert list((tmp_path / "outputs" / "train").rglob(".submitit")) or list(tmp_path.rglob(".submitit"))
    trained = runs.find_runs(tmp_path / "outputs" / "train")
    assert len(trained) == 1
    launched = list((tmp_path / "rep" / "jobs").iterdir())
    report = run(plan, tmp_path / "rep", "submitit_local")
    assert report["rows_with_results"] == ["stage1_free_kick"]
    assert len(runs.find_runs(tmp_path / "outputs" / "train")) == 1
    assert list((tmp_path / "rep" / "jobs").iterdir()) == launched   # nothing launched again
