"""No way around the locks: an override (or a file that feeds overrides) that would import or call code, or a
Hydra setting outside the allowlist, is refused in one line before any work; the settings users need pass."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from robonaldo.cli.commands import app
from robonaldo.cli.overrides import override_problem, plan_file_problem

runner = CliRunner()


@pytest.mark.parametrize("override", [
    "+hydra.callbacks.x._target_=torch.load",
    "+hydra.callbacks.x.f=payload.pt",
    "hydra.callbacks.output_check._target_=builtins.open",
    "+hydra.job.env_set.X=1",
    "hydra.job.chdir=true",
    "+foo._target_=os.system",
    "hydra.launcher._target_=os.system",
    "+report={_target_: builtins.exec}",
    "~hydra.callbacks",
    "hydra.searchpath=[pkg://os]",
    "+plan=job0",
    "--config-dir=/tmp",
    "--config-name=evil",
])
def test_overrides_that_import_or_call_are_refused_before_any_work(override, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", override, "train.max_iterations=1", "env.num_envs=2"])
    assert r.exit_code == 1, r.output
    assert r.output.startswith("robonaldo train: ") and len(r.output.strip().splitlines()) == 1, r.output
    assert "Traceback" not in r.output and not (tmp_path / "outputs").exists()


def test_a_plus_key_that_the_schema_lacks_fails_naming_the_valid_keys(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", "+foo=1"])
    assert r.exit_code == 1 and "unknown config key 'foo'" in r.output and "valid keys of the config" in r.output
    r = runner.invoke(app, ["eval", "~trian.max_iterations"])
    assert r.exit_code == 1 and "did you mean 'train'" in r.output


def test_a_term_new_to_its_table_is_refused_naming_the_table_and_where_to_add_it(tmp_path, monkeypatch):
    """Hydra would fail with OmegaConf's 'dict is not a subclass of TermCfg'; a new parameter of an existing term
    passes, and so does a new event, which OmegaConf does build."""
    from robonaldo.cli.commands import added_term_problem, check_override_keys
    from robonaldo.core.config import term_table_of

    assert term_table_of("termination.anchor_drift.params.threshold") == ("termination", "anchor_drift")
    assert term_table_of("reward.motion.foo") == ("reward.motion", "foo")
    assert term_table_of("reward.motion") is None and term_table_of("train.max_iterations") is None
    monkeypatch.chdir(tmp_path)
    for o in ("+termination.anchor_drift.params.threshold=0.5", "+termination.anchor_drift={params:{threshold:0.5}}"):
        r = runner.invoke(app, ["train", "stage=1", o])
        assert r.exit_code == 1 and len(r.output.strip().splitlines()) == 1, r.output
        assert "termination has no term 'anchor_drift' (it has anchor_height, anchor_orientation" in r.output
        assert "termination: {anchor_drift: {params: {...}}}" in r.output and "Traceback" not in r.output
    assert "reward.motion has no term 'foo'" in added_term_problem("+reward.motion.foo.weight=1",
                                                                   "reward.motion.foo.weight", [])
    assert added_term_problem("+termination.anchor_height.params.x=1", "termination.anchor_height.params.x", []) is None
    check_override_keys("train", ["stage=1", "+termination.anchor_height.params.x=1"])   # no exit
    assert added_term_problem("+events.reset.foo.params.x=1", "events.reset.foo.params.x", ["stage=1"]) is None


@pytest.mark.parametrize("command", ["eval", "play", "export"])
def test_a_command_that_opens_a_checkpoint_refuses_a_key_of_what_the_policy_was_trained_on(command, tmp_path,
                                                                                            monkeypatch):
    """The checkpoint's stage (terminations, ...), reward, observation ... replace the user's in eval, play and
    export: such an override is refused in one line, not silently replaced; a group choice is not (it selects the
    run), and train takes the key."""
    from robonaldo.cli.commands import check_override_keys

    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, [command, "checkpoint=nowhere.pt", "stage.eef_dz_termination=0.5"])
    assert r.exit_code == 1 and len(r.output.strip().splitlines()) == 1, r.output
    assert r.output.startswith(f"robonaldo {command}: stage.eef_dz_termination: {command} takes the policy's stage")
    assert "experiment.alive=fall" in r.output and "Traceback" not in r.output
    check_override_keys(command, ["stage=2", "regime=moving", "eval.episodes=8", "dr=none"])   # the user's: no exit
    check_override_keys("train", ["stage.eef_dz_termination=0.5", "reward.task.ball_velocity.weight=0"])


@pytest.mark.parametrize("override", ["hydra.run.dir=out/x", "hydra.sweep.dir=out/s", "hydra.sweep.subdir=j",
                                      "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "hydra.verbose=true",
                                      "stage=2", "train.max_iterations=3", "+report.related_work.X=[true]"])
def test_the_settings_users_need_pass(override):
    assert override_problem(override, [override]) is None


def test_plan_files_are_checked_like_overrides(tmp_path):
    plans = tmp_path / "plan"
    plans.mkdir()
    (plans / "job0.yaml").write_text("# @package _global_\ndefaults: [{stage: '2'}, _self_]\nseed: 1\n")
    search = f"hydra.searchpath=[file://{tmp_path}]"
    assert override_problem(search, [search, "+plan=job0"]) is None
    assert override_problem("+plan=job0", [search, "+plan=job0"]) is None
    (plans / "job1.yaml").write_text("# @package _global_\nhydra:\n  callbacks:\n    x: {_target_: os.system}\n")
    assert "job1.yaml sets hydra, hydra.callbacks.x._target_" in override_problem(search, [search])
    (plans / "job1.yaml").write_text("defaults: [{override hydra/launcher: joblib}]\n")
    assert "defaults[0]" in plan_file_problem(plans / "job1.yaml")


def test_reproduce_checks_the_overrides_it_writes_into_every_plan(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["reproduce", "table=main", "rows=stage1_free_kick", "--dry-run",
                            "+hydra.callbacks.x._target_=os.system"])
    assert r.exit_code == 1 and "_target_ would import and call code" in r.output
    assert not Path("outputs").exists()
