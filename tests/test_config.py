import re

import pytest
from hydra import compose, initialize_config_module
from hydra.errors import ConfigCompositionException, MissingConfigException
from omegaconf.errors import ValidationError

from robonaldo.cli.compose import config_groups, quote_numeric_group_choices
from robonaldo.core.config import Config, UnknownConfigKeyError, to_object
from tests.conftest import PAPER, require


def _compose(overrides):
    with initialize_config_module(config_module="robonaldo.conf", version_base="1.3"):
        return compose("config", overrides=quote_numeric_group_choices(overrides, config_groups()))


@pytest.mark.parametrize("stage", ["1", "2", "3"])
def test_every_stage_composes_to_typed_config(stage):
    cfg = to_object(_compose([f"stage={stage}"]))
    assert isinstance(cfg, Config)
    assert cfg.stage.id == int(stage)


@pytest.mark.parametrize("group,option", [("dr", "none"), ("regime", "moving"), ("motion", "right_kick")])
def test_other_group_options_compose(group, option):
    cfg = to_object(_compose([f"{group}={option}"]))
    assert getattr(cfg, group) is not None


def test_numeric_group_choices_are_quoted():
    groups = config_groups()
    assert "stage" in groups
    assert quote_numeric_group_choices(["stage=3", "seed=3", "stage=1,3"], groups) == [
        'stage="3"', "seed=3", 'stage="1","3"']


def test_unknown_option_lists_valid_ones():
    with pytest.raises(MissingConfigException) as e:
        _compose(["ablation=no_planer"])
    assert "none" in str(e.value.options) or "none" in str(e.value)


def test_misspelt_key_and_wrong_type_fail():
    with pytest.raises(ConfigCompositionException):
        _compose(["train.max_iteration=5"])
    with pytest.raises(ConfigCompositionException) as e:
        _compose(["train.max_iterations=abc"])
    assert isinstance(e.value.__cause__, ValidationError)


def test_added_keys_are_rejected():
    cfg = _compose(["+train.max_iteration=5"])
    with pytest.raises(UnknownConfigKeyError, match="max_iteration"):
        to_object(cfg)
    with pytest.raises(UnknownConfigKeyError, match="bogus"):
        to_object(_compose(["+reward.motion.motion_body_pos.bogus=1"]))


def test_curriculum_weights_match_the_paper():
    """conf/stage/* against the paper's Table "Three-stage curriculum" (parsed from the .tex)."""
    tex = require(PAPER).read_text()
    table = tex[tex.index(r"\label{tab:curriculum}"):]
    table = table[:table.index(r"\end{tabular}")]

    def row(name):
        line = next(l for l in table.splitlines() if l.strip().startswith(name))
        return [float(x) for x in re.findall(r"(\d+\.\d+)", line)[:3]]

    w_task, w_reg, w_motion = row(r"$w_{\text{task}}$"), row(r"$w_{\text{reg}}$"), row(r"$w_{\text{motion}}$")
    for i, stage in enumerate(["1", "2", "3"]):
        s = to_object(_compose([f"stage={stage}"])).stage
        assert (s.w_task, s.w_reg, s.w_motion) == (w_task[i], w_reg[i], w_motion[i])
    assert to_object(_compose(["stage=3"])).stage.w_motion_loco == 0.1


@pytest.mark.parametrize("overrides, expected", [
    (["env.num_envs=256", "sim.nthread=1", "train=quick", "scale=paper", "logger=none", "seed=3"], {}),
    (["stage=3", "ablation=no_planner"], {}),   # an ablation's own values are its defaults
    (["train=cpu_long"], {"motion.sampling": {"value": "uniform", "default": "adaptive"}}),  # a preset's are not
    (["train=cpu_long_drift"], {"motion.sampling": {"value": "uniform", "default": "adaptive"},
                                "termination.anchor_drift": {"value": {"fn": None, "params": {"threshold": 0.5}},
                                                             "default": None}}),
    (["stage=2", "method=amp"], {}),
    (["reward.motion.motion_anchor_pos.weight=0.5"],
     {"reward.motion.motion_anchor_pos.weight": {"value": 0.5, "default": 0.1}}),
    (["stage=2", "~reward.reg.feet_slip"], {"reward.reg.feet_slip": {"value": None, "default": {
        "weight": -0.01, "sigma": None, "params": {}, "fn": None, "stages": None, "always_active": False}}}),
    (["sim.timestep=0.004", "env.episode_length_s=5"],
     {"sim.timestep": {"value": 0.004, "default": 0.005}, "env.episode_length_s": {"value": 5.0, "default": 10.0}}),
])
def test_paper_deviations_name_what_a_training_sets_otherwise_than_conf(overrides, expected):
    from robonaldo.cli.compose import compose_config, paper_deviations
    from robonaldo.learn.train import asdict_safe

    assert paper_deviations(asdict_safe(compose_config(overrides))) == expected


def test_paper_deviations_count_a_removed_table_and_skip_another_versions_fields():
    from robonaldo.cli.compose import compose_config, paper_deviations
    from robonaldo.learn.train import asdict_safe

    found = paper_deviations(asdict_safe(compose_config(["dr=none"])))
    assert set(found) == {"dr.reset.randomize_robot_contact", "dr.reset.randomize_torso_com",
                          "dr.reset.randomize_joint_default_offset", "dr.reset.randomize_actuator_delay",
                          "dr.interval.push_robot"}
    assert all(d["value"] is None for d in found.values())
    saved = asdict_safe(compose_config([]))
    del saved["stage"]["w_loco"], saved["eval"]   # written by a version without them
    saved["stage"]["a_field_of_another_version"] = 1.0
    assert paper_deviations(saved) == {}
