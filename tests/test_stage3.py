"""Stage 3 in the environment: the locomotion clock, the trigger, the modes, the reward modulation, the ablations,
and a kinematic replay of the kick on an incoming ball (paper Sec. "Stage 3", appendix "Heuristic planner")."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
import torch

from robonaldo.cli.compose import compose_config
from robonaldo.task.env import SoccerEnv
from robonaldo.task.modes import KICK, LOCO
from robonaldo.core.rotations import quat_apply_inverse

CHECK = Path(__file__).resolve().parents[1] / "benchmarks" / "stage3_kinematic_check.py"


def env_of(*overrides, n=4, evaluation=False) -> SoccerEnv:
    return SoccerEnv(compose_config(["stage=3", "dr=none", f"env.num_envs={n}", *overrides]), evaluation=evaluation)


def kinematic_check():
    spec = importlib.util.spec_from_file_location("stage3_kinematic_check", CHECK)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.kinematic_check


def test_locomotion_holds_the_clock_and_the_anchor_cue_is_the_command():
    env = env_of()
    try:
        p = env.cfg.stage.planner
        for _ in range(3):
            env.step(torch.zeros(env.num_envs, env.num_actions))
        loco = env.modes.mode == LOCO
        assert loco.any()
        assert (env.frame[loco] == p.loco_frame).all()
        # the critic's (clean) anchor cue is the command in the robot anchor frame, not the reference anchor
        obs = env.get_observations()["critic"][:, env.critic_layout["anchor_pos_b"]]
        cmd = env.modes.command.pos_w
        expected = quat_apply_inverse(env.robot.anchor_quat_w, cmd - env.robot.anchor_pos_w)
        torch.testing.assert_close(obs, expected)
        assert not torch.allclose(cmd, env.ref.anchor_pos_w)
    finally:
        env.close()


@pytest.mark.parametrize("evaluation", [False, True])
def test_a_trigger_snaps_the_clock_to_tau_kick_and_places_the_reference_on_the_robot(evaluation):
    env = env_of("controller=scripted", "controller.trigger_step=2", n=16, evaluation=evaluation)
    try:
        p = env.cfg.stage.planner
        for _ in range(2):
            env.step(torch.zeros(env.num_envs, env.num_actions))
        kicking = env.modes.mode == KICK
        assert kicking.all(), env.modes.mode
        f = env.frame
        if evaluation:
            assert (f == p.tau_kick).all()
        else:
            assert ((f >= p.tau_kick - p.window) & (f <= p.tau_kick + p.window)).all()
            assert f.unique().numel() > 1   # jittered
        # the reference anchor at the entry frame sits on the robot's anchor (xy), facing its heading
        torch.testing.assert_close(env.ref.anchor_pos_w[:, :2], env.robot.anchor_pos_w[:, :2], atol=1e-5, rtol=0)
        # the stabilization pose is the anchor at the trigger; the clock advances while kicking
        before = env.frame.clone()
        env.step(torch.zeros(env.num_envs, env.num_actions))
        alive = ~env.terminated
        assert (env.frame[alive] == before[alive] + 1).all()
    finally:
        env.close()


def test_motion_terms_are_discounted_in_locomotion_and_relaxed_near_the_ball():
    env = env_of(n=8)
    try:
        rm, st = env.rewards, env.cfg.stage
        relax = st.proximity_relaxation
        d = (env.robot.kick_foot_pos - env.ball.pos).norm(dim=-1)
        env.modes.mode[:4] = KICK   # half the worlds kicking
        total = rm.compute(env)
        expected = torch.zeros_like(total)
        for term in rm.terms:
            v = term.fn(env).float() * term.weight
            if term.group == "motion":
                mu = relax.mu[term.name]
                g = mu + (1 - mu) * ((d - relax.d_near) / (relax.d_far - relax.d_near)).clamp(0, 1)
                v = v * g * torch.where(env.modes.mode == LOCO, st.w_motion_loco / st.w_motion, 1.0)
            expected += v
        torch.testing.assert_close(total, expected)
        assert {t.name for t in rm.terms if t.group == "loco"} == {"velocity_tracking", "feet_air_time"}
    finally:
        env.close()


def test_no_planner_is_stage2_clock_under_stage3_balls():
    env = env_of("ablation=no_planner", n=64)
    try:
        assert env.modes is None
        assert not [t for t in env.rewards.terms if t.group == "loco"]
        speed = env.ball.vel[:, :2].norm(dim=-1)
        assert speed.max() > 2.0 and speed.max() <= 5.0 + 1e-4     # Stage 3's 0-5 m/s
        assert env.frame.unique().numel() > 1                       # the Stage-2 start-frame sampling
    finally:
        env.close()


def test_kick_entry_sampling_is_adaptive_unless_ablated():
    env = env_of(n=2)
    try:
        m = env.modes
        m.entry_failed.zero_()
        m.entry_failed[3] = 10.0
        draws = m.sample_entry(4000, torch.Generator().manual_seed(0), env.device)
        assert (draws == 3).float().mean() > 0.9
    finally:
        env.close()
    env = env_of("ablation=no_adaptive_sampling", n=2)
    try:
        m = env.modes
        m.entry_failed[3] = 10.0
        draws = m.sample_entry(4000, torch.Generator().manual_seed(0), env.device)
        share = (draws == 3).float().mean()
        assert abs(share - 1 / (2 * m.cfg.window + 1)) < 0.02
    finally:
        env.close()


def test_an_ablation_of_another_stage_is_refused_by_name():
    from robonaldo.task.implemented import InvalidCombination

    with pytest.raises(InvalidCombination, match="ablation=no_planner applies to stage 3, not stage=1"):
        SoccerEnv(compose_config(["stage=1", "ablation=no_planner"]), num_envs=1)


def test_kinematic_kick_meets_an_incoming_ball_inside_the_kick_window(capsys):
    """The reference replayed kinematically, the planner triggering on a ball rolling in from the side at 2 m/s:
    the kick foot meets it inside the kick window, then stabilization lasts t_stab steps."""
    out = kinematic_check()(speed=2.0)
    with capsys.disabled():
        print(f"\nkinematic check: trigger step {out['trigger_step']}, contact step {out['contact_step']} at "
              f"frame {out['contact_frame']} (window {out['kick_window_frames']}), foot-ball gap "
              f"{out['min_foot_ball_gap_m']:.3f} m, ball {out['ball_speed_after']:.1f} m/s after")
    assert out["ok"], out
    assert out["ball_speed_after"] > 5.0
    t_stab = compose_config(["stage=3"]).stage.planner.t_stab
    assert out["stabilization_steps"] == t_stab
    no_stab = kinematic_check()(speed=2.0, overrides=("ablation=no_stabilization",))
    assert no_stab["ok"] and no_stab["stabilization_steps"] == 0


def test_the_methods_removes_is_honoured_never_ignored():
    """``removes`` is typed (``Removable``) and the Stage-3 modes read the method's as well as the ablation's:
    method.removes=[stabilization] removes the stabilization mode as ablation=no_stabilization does."""
    from robonaldo.core.config import Removable

    env = env_of(n=2)
    try:
        full = env.modes.t_stab
        assert full > 0 and env.modes.adaptive
    finally:
        env.close()
    for override in ("method.removes=[stabilization]", "ablation=no_stabilization"):
        env = env_of(override, n=2)
        try:
            assert env.modes.t_stab == 0 and env.modes.adaptive, override
        finally:
            env.close()
    env = env_of("method.removes=[adaptive_sampling]", n=2)
    try:
        assert not env.modes.adaptive and env.modes.t_stab == full
    finally:
        env.close()
    from typer.testing import CliRunner

    from robonaldo.cli.commands import app

    for override, valid in (("method.removes=[sideways]", "adaptive_sampling"), ("method.reward_weights=absolute",
                                                                                  "table")):
        r = CliRunner().invoke(app, ["train", "stage=3", override])
        lines = [ln for ln in r.output.splitlines() if ln.strip()]
        assert r.exit_code == 1 and len(lines) == 1 and override in lines[0] and valid in lines[0], r.output
    with pytest.raises(Exception, match="sideways"):   # composing directly, the schema refuses it too
        compose_config(["stage=3", "method.removes=[sideways]"])
    assert {r.value for r in Removable} == {"planner", "stabilization", "adaptive_sampling"}
