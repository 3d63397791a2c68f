import json
import operator
from pathlib import Path

import mujoco
import pytest
from typer.testing import CliRunner

from robonaldo.cli.commands import app

runner = CliRunner()


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)


def test_help_lists_commands():
    r = runner.invoke(app, ["--help"])
    assert r.exit_code == 0
    for cmd in ("train", "eval", "report", "bench", "motion", "scene", "play", "experiments"):
        assert cmd in r.output
    # and the config groups with their options
    text = " ".join(r.output.split())   # rich wraps the epilog
    assert "Config groups" in text and "stage: 1, 2, 3" in text
    assert "ablation: hdmi_reward, no_adaptive_sampling, no_planner, no_stabilization, none" in text


def test_report_without_arguments_reads_outputs_here_or_says_what_to_do(tmp_path):
    r = runner.invoke(app, ["report"])
    assert r.exit_code == 1 and "neither outputs/ nor multirun/ exists" in r.output and "Traceback" not in r.output
    (tmp_path / "outputs").mkdir()
    r = runner.invoke(app, ["report"])   # a folder without results: the report's own message
    assert r.exit_code == 1 and "no summary.json under ['outputs']" in r.output


def test_experiments_lists_the_17_rows_with_their_status():
    r = runner.invoke(app, ["experiments", "--json"])
    assert r.exit_code == 0, r.output
    rows = json.loads(r.output)
    assert len(rows) == 17 and [x["order"] for x in rows] == list(range(1, 18))
    by = {x["row"]: x for x in rows}
    assert by["stage3_moving"]["status"] == "trainable" and by["stage3_moving"]["results"] == 0
    assert all(x["status"] == "trainable" or x["status"].startswith("not implemented: needs ") for x in rows)


def test_train_cfg_job_prints_composed_stage():
    r = runner.invoke(app, ["train", "--cfg", "job", "stage=2"])
    assert r.exit_code == 0, r.output
    assert "name: adapt" in r.output and "w_task: 0.8" in r.output


def test_cfg_job_validates_like_a_run(tmp_path):
    r = runner.invoke(app, ["train", "--cfg", "job", "+env.num_envz=3"])
    assert r.exit_code == 1
    assert "unknown config key 'env.num_envz'" in r.output and "did you mean 'env.num_envs'" in r.output
    assert "num_envs: 64" not in r.output
    assert not (tmp_path / "outputs").exists()


def test_bad_option_fails_before_work(tmp_path):
    r = runner.invoke(app, ["train", "ablation=no_planer", "--cfg", "job"])
    assert r.exit_code != 0
    assert not (tmp_path / "outputs").exists()


def test_report_without_results_is_a_clear_error(tmp_path):
    r = runner.invoke(app, ["report", str(tmp_path / "none")])
    assert r.exit_code == 1 and "no results" in r.output


def test_bench_writes_json_in_run_dir(tmp_path):
    r = runner.invoke(app, ["bench", "bench.num_envs=4", "bench.steps=3", "bench.repeats=1", "sim.nthread=2"])
    assert r.exit_code == 0, r.output
    files = list((tmp_path / "outputs" / "bench").glob("*/*/bench.json"))
    assert len(files) == 1
    result = json.loads(files[0].read_text(), parse_constant=lambda c: pytest.fail(f"{c} in bench.json"))
    assert set(result["rows"]) == {"raw_rollout", "backend_step", "env_step", "ppo_iteration"}
    assert all(row["phys_steps_per_s"] > 0 for row in result["rows"].values())
    assert 0 < result["rows"]["env_step"]["backend_share"] < 1
    parts = result["ppo_breakdown"]
    assert set(parts) == {"env_step", "policy_inference", "value_estimates", "act_rest", "storage", "update"}
    assert 0.5 < sum(p["share_of_iteration"] for p in parts.values()) <= 1.0 + 1e-9   # parts of one iteration
    assert set(result["targets"]) == {"backend_step / raw_rollout", "env_step / backend_step (its own backend calls)",
                                      "policy inference / ppo_iteration"}
    for t in result["targets"].values():
        op, bound = t["target"].split()
        assert t["met"] == {">=": operator.ge, "<=": operator.le}[op](t["value"], float(bound))
    assert (files[0].parent / ".hydra" / "config.yaml").exists()


def test_multirun_makes_one_job_dir_per_seed(tmp_path):
    r = runner.invoke(app, ["bench", "-m", "seed=0,1", "bench.num_envs=2", "bench.steps=1", "bench.repeats=1"])
    assert r.exit_code == 0, r.output
    jobs = sorted(p.parent.name for p in (tmp_path / "outputs" / "bench").glob("*/*/*/bench.json"))
    assert jobs == ["0", "1"]


def test_scene_writes_loadable_xml(tmp_path):
    out = tmp_path / "scene.xml"
    r = runner.invoke(app, ["scene", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "actuators" in r.output
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.nu == 29 and abs(m.body_subtreemass[m.body("pelvis").id] - 33.34) < 0.01


def test_errors_a_user_hits_are_one_clear_line():
    # a misspelt key names the closest valid one (Hydra alone suggests appending it with +)
    r = runner.invoke(app, ["train", "trian.max_iterations=3"])
    assert r.exit_code == 1 and "did you mean 'train'?" in r.output and "valid keys of the config:" in r.output
    r = runner.invoke(app, ["eval", "eval.episode=3"])
    assert r.exit_code == 1 and "did you mean 'eval.episodes'?" in r.output
    # a trials CSV that is not there, before any work
    (Path.cwd() / "outputs").mkdir()
    r = runner.invoke(app, ["report", "outputs", "--trials", "missing.csv"])
    assert r.exit_code == 1 and "--trials missing.csv: no such file" in r.output and "Traceback" not in r.output


def test_training_on_an_unfetched_motion_says_how_to_get_it(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBONALDO_CACHE", str(tmp_path / "empty-cache"))   # right_kick neither packaged nor cached
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", "motion=right_kick", "env.num_envs=2"])
    assert r.exit_code == 1 and "robonaldo motion fetch" in r.output and "motion import" in r.output
    assert not list((tmp_path / "outputs").rglob("*.log")), "a failed command leaves no run dir"


def test_ctrl_c_before_a_command_handles_it_is_one_line_and_status_130(monkeypatch, capsys):
    import robonaldo.cli.commands
    from robonaldo.cli.entry import main

    def interrupted():
        raise KeyboardInterrupt
    monkeypatch.setattr(robonaldo.cli.commands, "main", interrupted)
    with pytest.raises(SystemExit) as e:
        main()
    assert e.value.code == 130 and capsys.readouterr().err == "interrupted (Ctrl-C)\n"


def test_ctrl_c_inside_an_import_ends_at_once_and_elsewhere_raises(tmp_path):
    """The console script's SIGINT handler: inside an import (where a KeyboardInterrupt can leave numpy half loaded)
    the process ends at once with one line and 130; outside one it raises KeyboardInterrupt as Python does."""
    import subprocess
    import sys

    (tmp_path / "cut.py").write_text("import os, signal, time\nos.kill(os.getpid(), signal.SIGINT)\ntime.sleep(5)\n"
                                     "print('import went on')\n")
    body = ("import os, signal, sys, time\nfrom robonaldo.cli.entry import on_ctrl_c\n"
            "signal.signal(signal.SIGINT, on_ctrl_c)\n"
            "try:\n    os.kill(os.getpid(), signal.SIGINT); time.sleep(5)\n"
            "except KeyboardInterrupt:\n    print('raised')\n"
            "sys.path.insert(0, sys.argv[1])\nimport cut\nprint('after the import')\n")
    p = subprocess.run([sys.executable, "-c", body, str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 130, (p.stdout, p.stderr)
    assert p.stdout == "raised\n" and p.stderr == "interrupted (Ctrl-C)\n"


def test_ctrl_c_while_a_run_is_starting_leaves_no_traceback(tmp_path):
    """SIGINT a second into ``robonaldo train`` (importing, composing, building the worlds): one line, status 130."""
    import signal
    import subprocess
    import sys
    import time

    script = Path(sys.executable).parent / "robonaldo"
    p = subprocess.Popen([str(script), "train", "stage=1", "train=quick", "logger=none"], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, (out, err)
    assert "Traceback" not in err and "Traceback" not in out
