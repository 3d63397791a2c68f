"""The project's synthesized kick (the shipped npz) passes the plausibility checks,
regenerates identically, compares with the official motion; the checks catch bad motions; inspect writes
its PNG and JSON. The kick stays inside the soft joint limits, the checks report soft-limit
violations, the motion carries the ball it was made for, no body names are hard-coded in synth and checks."""

import ast
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from robonaldo.cli.commands import app
from robonaldo.motion import checks
from robonaldo.motion.format import ARRAYS, Motion
from robonaldo.motion.kinematics import g1_model, motion_from_trajectory
from robonaldo.motion.synth import load_params, shipped_path, synthesize
from tests.conftest import MJ_FROM_IL, REFERENCE, require

OFFICIAL = REFERENCE / "motions" / "right_kick.npz"
OFFICIAL_BALL = (0.25, 1.0, 0.12)  # the official code's nominal ball, env frame (official-robonaldo-code.md s. 8)
runner = CliRunner()


@pytest.fixture(scope="module")
def shipped() -> Motion:
    return Motion.load(shipped_path())


@pytest.fixture(scope="module")
def report(shipped, cfg) -> checks.MotionChecks:
    """The checks against the ball the synthesis aims at (conf's ball_nominal: the sole sweeps its centre)."""
    return checks.check_motion(shipped, cfg.scene.ball_nominal, soft_limit_factor=cfg.robot.soft_joint_limit_factor,
                               feet=cfg.robot.feet_bodies)


@pytest.fixture(scope="module")
def official() -> Motion:
    """The official kick in MuJoCo order, rebuilt through the project's G1 (its own world frame)."""
    z = np.load(require(OFFICIAL))
    return motion_from_trajectory(z["body_pos_w"][:, 0].astype(float), z["body_quat_w"][:, 0].astype(float),
                                  z["joint_pos"][:, MJ_FROM_IL].astype(float), source="official right_kick.npz",
                                  strike_frame=265, tau_kick=240)


# ------------------------------------------------------------------------------------ the shipped motion

def test_shipped_metadata(shipped, cfg):
    assert shipped.source.startswith("robonaldo motion synth")
    assert shipped.kick_foot == cfg.robot.kick_foot == "right_ankle_roll_link"
    assert shipped.num_frames == load_params()["num_frames"] == 612
    from robonaldo.cli.compose import compose_config

    assert shipped.tau_kick == compose_config(["stage=3"]).stage.planner.tau_kick < shipped.strike_frame


def test_starts_and_ends_standing_in_the_default_pose(shipped, cfg):
    from robonaldo.sim.scene.g1 import default_joint_pos

    default = default_joint_pos(cfg.robot)
    assert np.abs(shipped.joint_pos[0] - default).max() < 0.01  # the soles made flat: ankle pitch +0.006 rad
    assert np.abs(shipped.joint_pos[-1] - default).max() < 0.02
    assert np.abs(shipped.joint_vel[-20:]).max() < 1e-3
    assert shipped.body_pos_w[-1, 0, 0] > 1.0  # it walked up to the ball and past it


def test_joint_limits_respected(report):
    assert report.joint_pos_violations == 0, report.joint_pos_worst
    assert report.joint_vel_violations == 0 and report.joint_vel_ratio <= 1.0, report.joint_vel_worst


def test_soft_joint_limits_respected_in_every_frame(shipped, cfg):
    """Perfect tracking of the reference must not be penalised by the joint-limit reward: every frame inside
    the soft ranges (midpoint +- factor x half-range of the model's jnt_range, computed here as env.py does)."""
    m = g1_model()
    rng = np.array([m.jnt_range[m.joint(n).id] for n in shipped.joint_names])
    mid, half = rng.mean(-1), (rng[:, 1] - rng[:, 0]) / 2 * cfg.robot.soft_joint_limit_factor
    outside = (shipped.joint_pos < mid - half) | (shipped.joint_pos > mid + half)
    bad = sorted({shipped.joint_names[j] for j in np.flatnonzero(outside.any(0))})
    assert not outside.any(), f"{int(outside.any(1).sum())} frames outside the soft limits: {bad}"
    # the joint speeds by finite differences (forward, and the stored central ones) under the motor limits
    from robonaldo.sim.scene.g1 import actuator_params

    limit = actuator_params(cfg.robot).velocity_limit
    assert (np.abs(np.diff(shipped.joint_pos, axis=0)) * shipped.fps <= limit).all()
    assert (np.abs(shipped.joint_vel) <= limit).all()


def test_checks_report_no_soft_limit_violation(report, cfg):
    assert report.soft_pos_violations == 0 and report.soft_limit_factor == cfg.robot.soft_joint_limit_factor


def test_the_motion_carries_the_ball_it_touches_at_the_strike(shipped, cfg):
    """ball_nominal: on the floor, ahead of the kick foot along its direction of travel, its surface touching
    the foot's sole at the strike frame (not before: the foot reaches it at its peak speed)."""
    r = cfg.scene.ball_radius
    assert not shipped.ball_nominal_derived and shipped.ball_radius == r
    ball = shipped.ball_nominal
    assert ball.shape == (3,) and ball[2] == pytest.approx(r)
    gap = checks.kick_foot_ball_distance(shipped, ball) - r  # ball surface to the foot's sole surface
    s = shipped.strike_frame
    assert abs(gap[s]) < 0.01
    assert gap[:s].min() > 0.05  # the foot comes from behind: no touch before the strike
    k = shipped.body_names.index(shipped.kick_foot)
    assert (ball - shipped.body_pos_w[s, k]) @ shipped.body_lin_vel_w[s, k] > 0  # in front of the foot
    # the plan aimed the sole through conf's ball centre: the touching ball lies a little further along
    assert 0.05 < ball[0] - cfg.scene.ball_nominal[0] < 0.25 and abs(ball[1] - cfg.scene.ball_nominal[1]) < 0.02


def test_feet_never_below_the_floor(report):
    assert report.min_foot_height > -0.005


def test_stance_foot_does_not_slide(report):
    assert report.max_stance_slide < 0.01


def test_com_over_the_support_polygon_outside_the_strike(report):
    assert report.flight_frames == 0
    assert report.com_margin > 0.0, f"CoM {100 * report.com_margin:.1f} cm outside at frame {report.com_margin_frame}"


def test_strike_foot_passes_through_the_ball(report, cfg):
    assert report.closest_approach < cfg.scene.ball_radius
    assert abs(report.closest_approach_frame - report.strike_frame) <= 3


def test_strike_speed_and_timing_like_the_official(report):
    assert 4.0 <= report.peak_speed <= 9.0
    assert report.peak_speed_frame == report.strike_frame
    assert 5.0 <= report.strike_frame / report.fps <= 5.6
    assert 11.0 <= report.duration_s <= 13.0


def test_synth_never_overwrites_the_packaged_motion(shipped):
    from robonaldo.motion.synth import shipped_path

    before = shipped_path().read_bytes()
    r = runner.invoke(app, ["motion", "synth", "--out", str(shipped_path())])
    assert r.exit_code == 1 and "is the packaged synth_kick.npz" in r.output and "Traceback" not in r.output
    assert shipped_path().read_bytes() == before


def test_regeneration_is_deterministic(tmp_path, shipped):
    """``robonaldo motion synth --out`` rebuilds the shipped file (to float32 storage precision)."""
    out = tmp_path / "synth.npz"
    r = runner.invoke(app, ["motion", "synth", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "peak foot speed" in r.output
    again = Motion.load(out)
    for key in ARRAYS:
        np.testing.assert_allclose(getattr(again, key), getattr(shipped, key), rtol=1e-6, atol=1e-6, err_msg=key)
    for key in ("strike_frame", "tau_kick", "kick_foot", "source", "fps", "ball_radius"):
        assert getattr(again, key) == getattr(shipped, key)
    np.testing.assert_allclose(again.ball_nominal, shipped.ball_nominal, atol=1e-6)


def test_official_motion_figures_for_comparison(official, report):
    """The same checks on the official clip (printed with -s). Its floor drifts (soles from -2.5 cm at
    the start to +6.6 cm at the end), so its contacts are also judged with an 8 cm threshold; its run-up is
    dynamic (flight phases, CoM ahead of the feet)."""
    for height in (checks.CONTACT_HEIGHT, 0.08):
        theirs = checks.check_motion(official, OFFICIAL_BALL, contact_height=height, soft_limit_factor=0.9)
        print(f"\nofficial right_kick.npz (contact below {100 * height:.0f} cm):\n  " + "\n  ".join(theirs.lines()))
    print("synthesized synth_kick.npz:\n  " + "\n  ".join(report.lines()))
    assert theirs.peak_speed_frame == 265 and 6.0 < theirs.peak_speed < 7.5
    assert theirs.closest_approach < 0.115
    assert theirs.joint_pos_violations == 0 and theirs.joint_vel_violations == 0
    assert theirs.soft_pos_violations == 13 and theirs.soft_pos_worst == "waist_pitch_joint"
    assert abs(report.peak_speed - theirs.peak_speed) < 1.5
    assert abs(report.strike_frame - theirs.strike_frame) <= 15


# ------------------------------------------------------------------------------- the checks can fail

def _replace(motion: Motion, **arrays) -> Motion:
    return dataclasses.replace(motion, **arrays)


def test_checks_flag_joint_limit_violations(shipped):
    m = g1_model()
    knee = shipped.joint_names.index("left_knee_joint")
    q = shipped.joint_pos.copy()
    q[100, knee] = m.jnt_range[m.joint("left_knee_joint").id, 1] + 0.05
    bad = checks.joint_range_excess(_replace(shipped, joint_pos=q))
    assert bad[100, knee] == pytest.approx(0.05) and (bad > 0).sum() == 1
    ratio = checks.joint_speed_ratio(_replace(shipped, joint_vel=shipped.joint_vel * 3.0))
    assert ratio.max() > 1.0


def test_checks_flag_feet_under_the_floor_and_sliding(shipped, cfg):
    sunk = shipped.body_pos_w - np.array([0.0, 0.0, 0.02])
    heights = checks.sole_height(_replace(shipped, body_pos_w=sunk), "left_ankle_roll_link")
    assert heights.min() == pytest.approx(checks.sole_height(shipped, "left_ankle_roll_link").min() - 0.02)
    feet = cfg.robot.feet_bodies
    contacts = checks.foot_contacts(shipped, feet)
    drift = shipped.body_pos_w.copy()
    drift[:, :, 0] += np.linspace(0.0, 0.5, shipped.num_frames)[:, None]  # the whole body skates forward
    slide, frame, _ = checks.single_support_slide(_replace(shipped, body_pos_w=drift), contacts, feet)
    assert slide > 0.01 and frame >= 0


def test_checks_flag_the_com_off_its_support(shipped, cfg):
    contacts = checks.foot_contacts(shipped, cfg.robot.feet_bodies)
    feet = [shipped.body_names.index(f) for f in cfg.robot.feet_bodies]
    leaning = shipped.body_pos_w.copy()
    others = [i for i in range(len(shipped.body_names)) if i not in feet]
    leaning[:, others, 1] += 0.5  # everything but the feet 0.5 m to the left
    margin = checks.support_margin(_replace(shipped, body_pos_w=leaning), contacts, cfg.robot.feet_bodies)
    assert margin.max() < 0.0


def test_checks_flag_soft_limit_violations(shipped, cfg):
    """A joint between its soft and hard limit: a soft violation only, with its frame count, joint and excess;
    the factor is an explicit argument (no factor: not checked)."""
    m = g1_model()
    knee = shipped.joint_names.index("left_knee_joint")
    lo, hi = m.jnt_range[m.joint("left_knee_joint").id]
    soft_hi = (lo + hi) / 2 + 0.9 * (hi - lo) / 2
    q = shipped.joint_pos.copy()
    q[100:103, knee] = soft_hi + 0.02  # still inside the model's range
    bad = _replace(shipped, joint_pos=q)
    found = checks.check_motion(bad, soft_limit_factor=0.9, feet=cfg.robot.feet_bodies)
    assert found.joint_pos_violations == 0
    assert found.soft_pos_violations == 3 and found.soft_pos_worst == "left_knee_joint"
    assert found.soft_pos_excess == pytest.approx(0.02)
    assert any(line.startswith("soft limits x0.9  3 frames outside, max 0.0200") for line in found.lines())
    assert checks.check_motion(bad, soft_limit_factor=0.95).soft_pos_violations == 0  # a wider soft range
    unchecked = checks.check_motion(bad)
    assert unchecked.soft_limit_factor is None and unchecked.soft_pos_violations == 0
    assert any("not checked" in line for line in unchecked.lines())
    np.testing.assert_allclose(checks.soft_joint_range(["left_knee_joint"], 1.0, m), [[lo, hi]])
    with pytest.raises(ValueError, match="soft joint limit factor"):
        checks.soft_joint_range(["left_knee_joint"], 1.5, m)


def test_sole_bodies_are_the_configured_feet(cfg):
    assert checks.sole_bodies() == tuple(cfg.robot.feet_bodies)


def test_ball_placement_touches_a_moving_foot_and_a_still_one(shipped):
    """strike_ball_position: the ball surface touches the foot's sole capsules (gap 0 to 1e-9) for any
    frame; a still foot gets its ball along its toe direction."""
    for frame in (shipped.strike_frame, shipped.strike_frame + 1, 0):
        ball, contact = checks.strike_ball_position(shipped, 0.115, frame)
        assert ball[2] == pytest.approx(0.115)
        assert checks.kick_foot_ball_distance(shipped, ball)[frame] == pytest.approx(0.115, abs=1e-9)
        assert np.linalg.norm(ball - contact) == pytest.approx(0.115, abs=1e-9)
    k = shipped.body_names.index(shipped.kick_foot)
    ball, _ = checks.strike_ball_position(shipped, 0.115, 0)  # standing still: in front of the toes (+x)
    assert ball[0] > shipped.body_pos_w[0, k, 0] + 0.1 and abs(ball[1] - shipped.body_pos_w[0, k, 1]) < 1e-6
    bigger, _ = checks.strike_ball_position(shipped, 0.2)
    assert bigger[0] > shipped.ball_nominal[0]  # a bigger ball sits further ahead


def test_no_body_name_literals_in_synth_and_checks():
    """Body names come from the robot config (feet, kick foot, anchor) or the model, not from literals."""
    from robonaldo.sim.scene.g1 import body_names

    motion_dir = Path(checks.__file__).parent
    for name in ("synth.py", "checks.py"):
        tree = ast.parse((motion_dir / name).read_text())
        keys = {id(n.slice) for n in ast.walk(tree) if isinstance(n, ast.Subscript)}  # p["pelvis"]: a yaml key
        literals = sorted({n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and id(n) not in keys
                           and isinstance(n.value, str) and (n.value in body_names() or n.value.endswith("_link"))})
        assert literals == [], f"{name} hard-codes body names {literals}"


def test_synth_rejects_a_kick_foot_the_recipe_does_not_kick_with(cfg):
    robot = dataclasses.replace(cfg.robot, kick_foot=cfg.robot.feet_bodies[0])
    with pytest.raises(ValueError, match="right-foot kick .* but robot.kick_foot is 'left_ankle_roll_link'"):
        synthesize(robot=robot, ball=cfg.scene.ball_nominal, ball_radius=cfg.scene.ball_radius, tau_kick=240)
    robot = dataclasses.replace(cfg.robot, feet_bodies=["left_ankle_roll_link"])
    with pytest.raises(ValueError, match="robot.feet_bodies must name the left and right foot"):
        synthesize(robot=robot, ball=cfg.scene.ball_nominal, ball_radius=cfg.scene.ball_radius, tau_kick=240)


def test_convex_hull_and_signed_distance():
    square = checks.convex_hull_2d(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [1, 0]]))
    assert len(square) == 4
    assert checks.signed_distance_to_polygon(np.array([0.5, 0.5]), square) == pytest.approx(0.5)
    assert checks.signed_distance_to_polygon(np.array([0.5, 0.9]), square) == pytest.approx(0.1)
    assert checks.signed_distance_to_polygon(np.array([2.0, 0.5]), square) == pytest.approx(-1.0)
    assert checks.signed_distance_to_polygon(np.array([2.0, 2.0]), square) == pytest.approx(-np.sqrt(2))


def test_foot_capsules_sole_touches_the_floor_when_flat():
    ends, radii = checks.foot_capsules("right_ankle_roll_link")
    assert ends.shape == (7, 2, 3) and np.allclose(radii, 0.01)
    assert (ends[..., 2].min() - radii.max()) == pytest.approx(-0.035)


# ------------------------------------------------------------------------------------------------ inspect

def test_inspect_writes_png_and_json(tmp_path, shipped):
    src = shipped.save(tmp_path / "kick.npz")
    r = runner.invoke(app, ["motion", "inspect", str(src)])
    assert r.exit_code == 0, r.output
    png, js = tmp_path / "kick_inspect.png", tmp_path / "kick_inspect.json"
    assert png.stat().st_size > 50_000
    summary = json.loads(js.read_text())
    assert summary["strike_frame"] == shipped.strike_frame
    # a machine without OpenGL still gets the plots
    assert summary["filmstrip"] == "rendered" or summary["filmstrip"].startswith("no OpenGL backend")
    assert len(summary["filmstrip_frames"]) == 8 and shipped.strike_frame in summary["filmstrip_frames"]
    assert "CoM margin" in r.output
    # the soft limits of conf's robot, the motion's own ball (touching the foot at the strike)
    assert summary["soft_limit_factor"] == 0.9 and summary["soft_pos_violations"] == 0
    assert "soft limits x0.9  0 frames outside" in r.output
    assert summary["ball_source"] == "motion" and summary["ball_nominal_derived"] is False
    np.testing.assert_allclose(summary["ball_pos"], shipped.ball_nominal)
    assert summary["strike_distance"] == pytest.approx(summary["ball_radius"], abs=1e-6)


def test_inspect_without_opengl_still_writes_the_plots(tmp_path, shipped, monkeypatch, capsys, cfg):
    from robonaldo.sim import render
    from robonaldo.motion import inspect

    def no_gl(width, height):
        raise render.RenderUnavailable("no OpenGL backend for offscreen rendering (test)")

    monkeypatch.setattr(render, "gl_context", no_gl)
    summary, report = inspect.inspect_file(shipped.save(tmp_path / "kick.npz"), tmp_path / "k.png",
                                           robot_cfg=cfg.robot, scene_cfg=cfg.scene, sim_cfg=cfg.sim)
    assert (tmp_path / "k.png").stat().st_size > 50_000 and (tmp_path / "k.json").exists()
    assert report["filmstrip"].startswith("no OpenGL backend") and "not rendered" in capsys.readouterr().out
    assert summary.strike_frame == shipped.strike_frame


def test_inspect_official_motion_without_rendering(tmp_path, official):
    src = official.save(tmp_path / "official.npz")
    out = tmp_path / "plots" / "official.png"
    r = runner.invoke(app, ["motion", "inspect", str(src), "--out", str(out), "--no-render",
                            "--ball", ",".join(map(str, OFFICIAL_BALL))])
    assert r.exit_code == 0, r.output
    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["peak_speed_frame"] == 265 and summary["filmstrip"] == "not requested"
    assert summary["ball_pos"] == list(OFFICIAL_BALL) and summary["ball_source"] == "given"
    # the official clip leaves the soft limits (waist pitch); a file without ball_nominal gets it derived
    assert summary["soft_pos_violations"] == 13 and summary["soft_pos_worst"] == "waist_pitch_joint"
    assert "soft limits x0.9  13 frames outside" in r.output and "(waist_pitch_joint)" in r.output
    assert summary["ball_nominal_derived"] is True and "derived on load" in r.output
    r = runner.invoke(app, ["motion", "inspect", str(src), "--out", str(out), "--no-render"])
    assert r.exit_code == 0, r.output
    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["ball_source"] == "motion" and summary["strike_distance"] == pytest.approx(0.115, abs=1e-6)


def test_inspect_rejects_a_bad_file_and_a_bad_ball(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, joint_pos=np.zeros((3, 29)))
    r = runner.invoke(app, ["motion", "inspect", str(bad)])
    assert r.exit_code == 1 and "missing keys" in r.output
    r = runner.invoke(app, ["motion", "inspect", str(bad), "--ball", "1,2"])
    assert r.exit_code == 2


def test_inspect_takes_a_motion_name(tmp_path, monkeypatch):
    """``motion inspect synth_kick`` finds the packaged motion and writes into the current directory; an unknown
    name says where it looked and how to make it."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ROBONALDO_CACHE", str(tmp_path / "cache"))
    r = runner.invoke(app, ["motion", "inspect", "synth_kick", "--no-render"])
    assert r.exit_code == 0, r.output
    summary = json.loads((tmp_path / "synth_kick_inspect.json").read_text())
    assert summary["strike_frame"] == 265 and (tmp_path / "synth_kick_inspect.png").is_file()
    r = runner.invoke(app, ["motion", "inspect", "no_such_kick"])
    assert r.exit_code == 1 and "motion 'no_such_kick' not found; searched" in r.output
    assert "robonaldo motion synth" in r.output and "motion.file" not in r.output
