"""Nothing silent: every option of every config group composes and builds an environment that takes a step, or
is refused by name; and every key of the composed config is read by the code, unless an allowlist says which
command reads it instead."""

from __future__ import annotations

import dataclasses
import importlib.util
from collections.abc import Mapping
from importlib import resources

import pytest
import torch

from robonaldo.task.implemented import NotImplementedFeature

# key prefixes that the environment does not read, and who does
READ_ELSEWHERE = {
    "train.max_iterations": "the training loop (robonaldo train)",
    "train.runs_root": "run lineage: where runs are found (robonaldo train, eval, runs)",
    "scale.name": "run lineage: the scale a run records, which reproduce matches (robonaldo train, reproduce)",
    "train.update_threads": "the PPO update's torch threads (robonaldo train, bench)",
    "train.dist_backend": "multi-GPU training under torchrun (robonaldo train)",
    "stage.init_from_stage": "stage chaining (robonaldo train)",
    "checkpoint": "robonaldo eval / train resume",
    "resume": "robonaldo train",
    "init_from": "robonaldo train",
    "eval.": "robonaldo eval (episodes, seeds, metric thresholds)",
    "bench.": "robonaldo bench",
    "report.": "robonaldo report",
    "experiment.": "the Table 1 row registry (robonaldo eval / report)",
    "stage.name": "a label for people (run tables)",
    "regime.name": "the evaluation summary's label (robonaldo eval)",
    "robot.name": "the checkpoint signature (robonaldo train)",
    "play.": "robonaldo play (video, viewer, camera)",
    "deploy.": "robonaldo export / sim2sim (robonaldo.deploy.export, robonaldo.deploy.loop, robonaldo.deploy.sim2sim)",
    "controller.": "the Stage-3 high-level controller (robonaldo.task.planner), read with the planner interface on",
}
NOT_BUILT: dict[str, list[str]] = {}   # stage options that are refused by name (none since Stage 3 landed)


class Tracked:
    """A read-recording view of a config dataclass."""

    def __init__(self, obj, path: str, seen: set):
        self.__dict__.update(_obj=obj, _path=path, _seen=seen)

    def __getattr__(self, name):
        return track(getattr(self._obj, name), f"{self._path}.{name}" if self._path else name, self._seen)


class TrackedDict(Mapping):
    def __init__(self, d: dict, path: str, seen: set):
        self._d, self._path, self._seen = d, path, seen

    def __getitem__(self, k):
        return track(self._d[k], f"{self._path}.{k}", self._seen)

    def __iter__(self):
        return iter(self._d)

    def __len__(self):
        return len(self._d)


def track(value, path: str, seen: set):
    seen.add(path)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return Tracked(value, path, seen)
    if isinstance(value, dict):
        return TrackedDict(value, path, seen)
    return value


def leaves(value, path: str = ""):
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            yield from leaves(getattr(value, f.name), f"{path}.{f.name}" if path else f.name)
    elif isinstance(value, dict) and value:
        for k, v in value.items():
            yield from leaves(v, f"{path}.{k}")
    else:
        yield path


def group_options() -> list[tuple[str, str]]:
    root = resources.files("robonaldo.conf")
    out = []
    for group in sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("_")):
        if group == "experiment":
            continue
        for f in sorted(root.joinpath(group).iterdir()):
            if f.name.endswith(".yaml"):
                out.append((group, f.name[:-5]))
    return out


def motion_available(cfg) -> bool:
    from robonaldo.motion.format import MotionFormatError
    from robonaldo.motion.paths import resolve_motion_path

    try:
        return resolve_motion_path(cfg.motion).exists()
    except (MotionFormatError, FileNotFoundError):
        return False


def interpolated() -> set[str]:
    """Keys that the packaged YAML reads through ${...} interpolations (e.g. a stage threshold in a term table)."""
    import re

    root, out = resources.files("robonaldo.conf"), set()
    for group in root.iterdir():
        files = [group] if group.name.endswith(".yaml") else (group.iterdir() if group.is_dir() else [])
        for f in files:
            if f.name.endswith(".yaml"):
                out |= set(re.findall(r"\$\{([a-z_.0-9]+)\}", f.read_text()))
    return out


def unread_keys(cfg, seen: set) -> list[str]:
    """Leaves nothing read: not seen, not under a node another key interpolates (``${stage.ball}``), not read
    elsewhere."""
    return [p for p in leaves(cfg) if p not in seen and not any(p.startswith(k + ".") for k in seen)
            and not any(p.startswith(k) for k in READ_ELSEWHERE)]


def build_and_step(cfg, seen: set) -> None:
    from robonaldo.task.env import SoccerEnv
    from robonaldo.learn.train import train_cfg_dict

    cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, num_envs=2))
    for evaluation in (False, True):
        env = SoccerEnv(track(cfg, "", seen), evaluation=evaluation)
        try:
            env.step(torch.zeros(2, env.num_actions))
        finally:
            env.close()
    train_cfg_dict(track(cfg, "", seen))


def owner_of(group: str, option: str) -> list[str]:
    """A term table that a method or an ablation selects (``groups``) is built with it (the tables must agree)."""
    from robonaldo.cli.compose import compose_config

    for owner in ("method", "ablation"):
        for g, o in group_options():
            if g == owner and compose_config([f"{g}={o}"]).__getattribute__(g).groups.get(group) == option:
                return [f"{g}={o}"]
    return []


@pytest.mark.parametrize("group,option", group_options())
def test_every_group_option_builds_and_every_key_is_read(group, option):
    from robonaldo.cli.compose import compose_config

    # a controller drives Stage 3's interface: build it there; a baseline's table with its method or ablation
    extra = (["stage=3"] if group == "controller" else []) + owner_of(group, option)
    cfg = compose_config([f"{group}={option}"] + extra)
    if cfg.stage.id not in cfg.ablation.stages:   # an ablation of another stage: refused by name, then built there
        from robonaldo.task.env import SoccerEnv
        from robonaldo.task.implemented import InvalidCombination

        with pytest.raises(InvalidCombination, match=f"ablation={cfg.ablation.name} applies to stage"):
            SoccerEnv(cfg, num_envs=1)
        cfg = compose_config([f"{group}={option}", f"stage={cfg.ablation.stages[0]}"] + extra)
    if group == "motion" and not motion_available(cfg):
        pytest.skip(f"motion={option} needs `robonaldo motion fetch` (not in this cache)")
    seen: set = interpolated()
    if group == "sim" and option == "warp" and importlib.util.find_spec("mujoco_warp") is None:
        from robonaldo.sim.physics import BackendUnavailable   # without the gpu extra: refused with what to install

        with pytest.raises(BackendUnavailable, match=r"pip install -e '.\[gpu\]'"):
            build_and_step(cfg, seen)
        return
    if group == "stage" and option in NOT_BUILT:
        with pytest.raises(NotImplementedFeature) as e:
            build_and_step(cfg, seen)
        for feature in NOT_BUILT[option]:
            assert feature in str(e.value)
        return
    build_and_step(cfg, seen)
    unread = unread_keys(cfg, seen)
    assert not unread, f"{group}={option}: config keys that nothing reads: {unread}"


def experiment_rows() -> list[str]:
    root = resources.files("robonaldo.conf").joinpath("experiment")
    return sorted(f.name[:-5] for f in root.iterdir() if f.name.endswith(".yaml") and f.name != "none.yaml")


@pytest.mark.parametrize("row", experiment_rows())
def test_every_experiment_row_builds_its_last_stage_or_is_refused_by_name(row):
    """An implemented row's last chain step builds and every key is read; any other row is refused, naming
    the stage, method or ablation it needs (never trained as RoboNaldo under its name)."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.core.chain import unbuilt_steps

    cfg = compose_config([f"experiment={row}"])
    last = cfg.experiment.chain[-1]
    seen: set = interpolated()
    missing = unbuilt_steps(cfg.experiment.chain)
    if missing:
        with pytest.raises(NotImplementedFeature) as e:
            build_and_step(cfg, seen)
        assert all(m in str(e.value) for m in missing)
        return
    cfg = compose_config([f"experiment={row}", f"stage={last.stage}", f"method={last.method}",
                          f"ablation={last.ablation}"])
    build_and_step(cfg, seen)
    unread = unread_keys(cfg, seen)
    assert not unread, f"experiment={row}: config keys that nothing reads: {unread}"


def test_an_experiment_the_config_does_not_carry_is_refused(cfg):
    from robonaldo.cli.compose import compose_config
    from robonaldo.task.env import SoccerEnv

    with pytest.raises(NotImplementedFeature, match="experiment=stage0_to_2 is S2, but this config is stage 1"):
        SoccerEnv(compose_config(["experiment=stage0_to_2", "stage=1"]), num_envs=1)
    with pytest.raises(NotImplementedFeature, match="experiment=amp_free_kick is S2 \\(amp\\), but this config is stage 2 "
                                                    "with method robonaldo"):
        SoccerEnv(compose_config(["experiment=amp_free_kick", "stage=2"]), num_envs=1)


def test_a_configured_but_unbuilt_feature_is_refused_by_name(cfg):
    from robonaldo.task.env import SoccerEnv

    off = dataclasses.replace(cfg, stage=dataclasses.replace(cfg.stage, id=4))
    with pytest.raises(NotImplementedFeature, match=r"stage=4 \(implemented: \[1, 2, 3\]\)"):
        SoccerEnv(off, num_envs=1)
    off = dataclasses.replace(cfg, method=dataclasses.replace(cfg.method, name="dagger"))
    with pytest.raises(NotImplementedFeature, match=r"method=dagger \(implemented: \['amp', 'paid', 'ppo', 'robonaldo'\]\)"):
        SoccerEnv(off, num_envs=1)
    # a method without the reference whose table still shows it is refused, never run with the reference in view
    from robonaldo.task.implemented import InvalidCombination

    no_ref = dataclasses.replace(cfg, method=dataclasses.replace(cfg.method, use_reference=False))
    with pytest.raises(InvalidCombination, match="use_reference=false.*shows .*ref_joint_pos"):
        SoccerEnv(no_ref, num_envs=1)
