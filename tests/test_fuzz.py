"""A fuzz test over the config schema: every numeric setting given NaN or a value of the wrong type, and every
ranged setting given a value just outside its range, is refused with one line naming the key (and the range),
no traceback and no run dir left behind."""

import pytest
from typer.testing import CliRunner

from robonaldo.cli import app
from robonaldo.config import RANGES, _fields, override_value_problem

runner = CliRunner()


def numeric_settings(cfg) -> list[tuple[str, object]]:
    return [(k, v) for k, v in _fields(cfg) if isinstance(v, (int, float)) and not isinstance(v, bool)]


def test_every_numeric_setting_refuses_nan_and_the_wrong_type(cfg):
    from robonaldo.compose import ConfigError, compose_config

    settings = numeric_settings(cfg)
    assert len(settings) > 100, len(settings)
    tried = 0
    for key, value in settings:
        if ".params." not in key:   # a term's params are untyped (the term function's keywords)
            kind = "an int" if isinstance(value, int) else "a float"
            assert override_value_problem(key, "abc") == f"{key}=abc: {key} is {kind}", key
            tried += 1
        if isinstance(value, float):
            with pytest.raises(ConfigError, match=f"{key}=nan: must be a finite number"):
                compose_config([f"{key}=nan"])
            tried += 1
    print(f"{len(settings)} numeric settings, {tried} bad values refused")


def _outside(key: str) -> str:
    low, high, open_low = RANGES[key]
    value = low if open_low else low - 1
    return str(value if isinstance(low, int) and not open_low else float(value))


@pytest.mark.parametrize("key", sorted(RANGES))
def test_a_ranged_setting_outside_its_range_is_one_line_and_leaves_nothing(key, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    command = {"eval": "eval", "bench": "bench"}.get(key.split(".")[0], "train")
    r = runner.invoke(app, [command, f"{key}={_outside(key)}"])
    assert r.exit_code == 1, r.output
    lines = [line for line in r.output.strip().splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("Config error: ") and key in lines[0] and "must be" in lines[0], \
        r.output
    assert "Traceback" not in r.output
    assert not (tmp_path / "outputs").exists() or not any(p.is_file() for p in (tmp_path / "outputs").rglob("*"))


def test_too_many_worlds_for_this_machine_is_refused_before_allocating(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", "env.num_envs=1000000000"])
    assert r.exit_code == 1 and "GiB available; use fewer worlds" in r.output and "MemoryError" not in r.output
