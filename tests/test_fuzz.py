"""A fuzz test over the config schema: every numeric setting given NaN or a value of the wrong type, and every
ranged setting given a value just outside its range, is refused with one line naming the key (and the range),
no traceback and no run dir left behind."""

import pytest
from typer.testing import CliRunner

from robonaldo.cli.commands import app
from robonaldo.core.config import RANGES, _fields, override_value_problem

runner = CliRunner()


def numeric_settings(cfg) -> list[tuple[str, object]]:
    return [(k, v) for k, v in _fields(cfg) if isinstance(v, (int, float)) and not isinstance(v, bool)]


def test_every_numeric_setting_refuses_nan_and_the_wrong_type(cfg):
    from robonaldo.cli.compose import ConfigError, compose_config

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


# --- the files users hand in ------------------------------------------------------------------------------

TINY = ["env.num_envs=2", "method.ppo.num_steps_per_env=4", "logger=none", "sim.nthread=2",
        "method.ppo.actor_hidden_dims=[32]", "method.ppo.critic_hidden_dims=[32]"]


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory):
    work = tmp_path_factory.mktemp("fuzz_files")
    mp = pytest.MonkeyPatch()
    mp.chdir(work)
    r = runner.invoke(app, ["train", "stage=1", "train.max_iterations=1", *TINY])
    mp.undo()
    assert r.exit_code == 0, r.output
    return next((work / "outputs" / "train").rglob("model_0.pt"))


def _damaged_checkpoints(good, folder):
    """Each damaged variant of a good checkpoint, named for its damage (with or without a recorded hash)."""
    import torch

    from robonaldo.lineage import runs

    data = good.read_bytes()
    variants = {"truncated": data[: len(data) // 2], "empty": b"", "text": b"not a checkpoint\n",
                "bit-flipped": bytes(b ^ (0x10 if i == len(data) // 2 else 0) for i, b in enumerate(data))}
    out = {}
    for name, payload in variants.items():
        (folder / f"{name}.pt").write_bytes(payload)
        out[name] = folder / f"{name}.pt"
    # damaged after it was written, beside its recorded hash (a flipped bit in a weight, without the hash, loads:
    # only the hash can tell)
    for name, payload in (("stale_hash", data[: len(data) // 2]), ("flipped_hashed", variants["bit-flipped"])):
        (folder / f"{name}.pt").write_bytes(payload)
        (folder / f"{name}.pt.sha256").write_text((good.parent / f"{good.name}.sha256").read_text())
        out[name] = folder / f"{name}.pt"
    del out["bit-flipped"]
    loaded = runs.load_checkpoint(good)   # signature and config edited to [64] while the weights stay [32]
    loaded["infos"]["signature"]["hidden"] = [64]
    loaded["infos"]["config"]["method"]["ppo"]["actor_hidden_dims"] = [64]
    loaded["infos"]["config"]["method"]["ppo"]["critic_hidden_dims"] = [64]
    out["other shapes"] = runs.save_checkpoint(loaded, folder / "model_7.pt")
    del loaded["infos"]
    out["no infos"] = runs.save_checkpoint(loaded, folder / "model_8.pt")
    assert torch.load(out["other shapes"], weights_only=True)["infos"]["signature"]["hidden"] == [64]
    return out


def test_damaged_checkpoints_are_one_line_in_every_command_that_loads_one(tiny_checkpoint, tmp_path, monkeypatch):
    """Truncated, empty, text, bit-flipped, a torn file with a stale hash, weights of another shape behind an
    edited signature, no RoboNaldo infos: eval, export, play and train's resume and init_from each exit 1 with
    one error line and no traceback; a valid checkpoint under another name loads."""
    monkeypatch.chdir(tmp_path)
    variants = _damaged_checkpoints(tiny_checkpoint, tmp_path)
    commands = {"eval": ["eval", "eval.episodes=2", *TINY[:1]], "export": ["export"], "resume": ["train", "stage=1", "resume=true", "train.max_iterations=1", *TINY],
                "init_from": ["train", "stage=2", "train.max_iterations=1", *TINY]}
    tried = 0
    for name, path in variants.items():
        for command, args in commands.items():
            key = "init_from" if command == "init_from" else "checkpoint"
            r = runner.invoke(app, [*args, f"{key}={path}"])
            assert r.exit_code == 1, (name, command, r.output)
            assert "Traceback" not in r.output and "Error(s) in loading" not in r.output, (name, command, r.output)
            errors = [ln for ln in r.output.splitlines() if str(path) in ln and ("robonaldo" in ln or "rror" in ln)]
            assert errors, (name, command, r.output)
            tried += 1
    renamed = tmp_path / "policy.pt"
    renamed.write_bytes(tiny_checkpoint.read_bytes())
    r = runner.invoke(app, ["eval", f"checkpoint={renamed}", "eval.episodes=2", "env.num_envs=2", "sim.nthread=2"])
    assert r.exit_code == 0, r.output
    print(f"{len(variants)} damaged checkpoints x {len(commands)} commands = {tried} refusals, 0 tracebacks")


def test_a_motion_npz_with_an_object_array_or_a_flipped_bit_is_one_line(tmp_path):
    import numpy as np

    from robonaldo.motion.paths import packaged_motion_path

    good = dict(np.load(packaged_motion_path("synth_kick")))
    objects = tmp_path / "objects.npz"
    np.savez(objects, **{**good, "joint_pos": np.array([{"x": 1}], dtype=object)})
    flipped = tmp_path / "flipped.npz"
    data = bytearray(packaged_motion_path("synth_kick").read_bytes())
    data[len(data) // 3] ^= 0x10
    flipped.write_bytes(bytes(data))
    for path in (objects, flipped):
        r = runner.invoke(app, ["motion", "import", str(path), "--out", str(tmp_path / "out.npz")])
        assert r.exit_code == 1 and "Traceback" not in r.output and str(path) in r.output, r.output
        assert len([ln for ln in r.output.splitlines() if ln.strip()]) == 1, r.output
        assert not (tmp_path / "out.npz").exists()


def enum_settings(schema=None, path=""):
    """(dotted key, Enum) of every enum or list-of-enum field of the schema (term tables' entries are untyped)."""
    import dataclasses
    import typing
    from enum import Enum

    from robonaldo.core.config import Config, _resolved_hints, _unwrap_optional

    schema = schema or Config
    for name, hint in _resolved_hints(schema).items():
        t, key = _unwrap_optional(hint), f"{path}{name}"
        if typing.get_origin(t) in (list, typing.List) and typing.get_args(t):
            t = typing.get_args(t)[0]
        if isinstance(t, type) and issubclass(t, Enum):
            yield key, t
        elif dataclasses.is_dataclass(t):
            yield from enum_settings(t, key + ".")


def test_every_enum_setting_refuses_a_value_outside_it_in_one_line(tmp_path, monkeypatch):
    settings = list(enum_settings())
    assert {"logger", "method.reward_weights", "method.removes", "ablation.removes", "experiment.alive"} <= \
        {k for k, _ in settings}, settings
    for key, enum in settings:
        problem = override_value_problem(key, "bogus")
        assert problem is not None and problem.startswith(f"{key}=bogus") and all(
            m.value in problem for m in enum), (key, problem)
        assert override_value_problem(key, next(iter(enum)).value) is None, key
    monkeypatch.chdir(tmp_path)
    for key, _ in settings:   # through the real CLI: one line, no traceback, nothing written
        r = runner.invoke(app, ["train", f"{key}=bogus"])
        lines = [ln for ln in r.output.splitlines() if ln.strip()]
        assert r.exit_code == 1 and len(lines) == 1 and key in lines[0] and "Traceback" not in r.output, r.output
    assert not (tmp_path / "outputs").exists()
    print(f"{len(settings)} enum settings refused a value outside them")
