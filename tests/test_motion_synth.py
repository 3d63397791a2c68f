"""Issue 3, items 4-5: the project's synthesized kick (the shipped npz) passes the plausibility checks,
regenerates identically, compares with the official motion; the checks catch bad motions; inspect writes
its PNG and JSON."""

import dataclasses
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from robonaldo.cli import app
from robonaldo.motion import checks
from robonaldo.motion.format import ARRAYS, Motion
from robonaldo.motion.kinematics import g1_model, motion_from_trajectory
from robonaldo.motion.synth import load_params, shipped_path
from tests.conftest import MJ_FROM_IL, REFERENCE, require

OFFICIAL = REFERENCE / "motions" / "right_kick.npz"
OFFICIAL_BALL = (0.25, 1.0, 0.12)  # the official code's nominal ball, env frame (official-robonaldo-code.md s. 8)
runner = CliRunner()


@pytest.fixture(scope="module")
def shipped() -> Motion:
    return Motion.load(shipped_path())


@pytest.fixture(scope="module")
def report(shipped, cfg) -> checks.MotionChecks:
    return checks.check_motion(shipped, cfg.scene.ball_nominal)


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
    from robonaldo.compose import compose_config

    assert shipped.tau_kick == compose_config(["stage=3"]).stage.planner.tau_kick < shipped.strike_frame


def test_starts_and_ends_standing_in_the_default_pose(shipped, cfg):
    from robonaldo.scene.g1 import default_joint_pos

    default = default_joint_pos(cfg.robot)
    assert np.abs(shipped.joint_pos[0] - default).max() < 0.01  # the soles made flat: ankle pitch +0.006 rad
    assert np.abs(shipped.joint_pos[-1] - default).max() < 0.02
    assert np.abs(shipped.joint_vel[-20:]).max() < 1e-3
    assert shipped.body_pos_w[-1, 0, 0] > 1.0  # it walked up to the ball and past it


def test_joint_limits_respected(report):
    assert report.joint_pos_violations == 0, report.joint_pos_worst
    assert report.joint_vel_violations == 0 and report.joint_vel_ratio <= 1.0, report.joint_vel_worst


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


def test_regeneration_is_deterministic(tmp_path, shipped):
    """``robonaldo motion synth --out`` rebuilds the shipped file (to float32 storage precision)."""
    out = tmp_path / "synth.npz"
    r = runner.invoke(app, ["motion", "synth", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "peak foot speed" in r.output
    again = Motion.load(out)
    for key in ARRAYS:
        np.testing.assert_allclose(getattr(again, key), getattr(shipped, key), rtol=1e-6, atol=1e-6, err_msg=key)
    for key in ("strike_frame", "tau_kick", "kick_foot", "source", "fps"):
        assert getattr(again, key) == getattr(shipped, key)


def test_official_motion_figures_for_comparison(official, report):
    """The same checks on the official clip (printed with -s). Its floor drifts (soles from -2.5 cm at
    the start to +6.6 cm at the end), so its contacts are also judged with an 8 cm threshold; its run-up is
    dynamic (flight phases, CoM ahead of the feet)."""
    for height in (checks.CONTACT_HEIGHT, 0.08):
        theirs = checks.check_motion(official, OFFICIAL_BALL, contact_height=height)
        print(f"\nofficial right_kick.npz (contact below {100 * height:.0f} cm):\n  " + "\n  ".join(theirs.lines()))
    print("synthesized synth_kick.npz:\n  " + "\n  ".join(report.lines()))
    assert theirs.peak_speed_frame == 265 and 6.0 < theirs.peak_speed < 7.5
    assert theirs.closest_approach < 0.115
    assert theirs.joint_pos_violations == 0 and theirs.joint_vel_violations == 0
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


def test_checks_flag_feet_under_the_floor_and_sliding(shipped):
    sunk = shipped.body_pos_w - np.array([0.0, 0.0, 0.02])
    heights = checks.sole_height(_replace(shipped, body_pos_w=sunk), "left_ankle_roll_link")
    assert heights.min() == pytest.approx(checks.sole_height(shipped, "left_ankle_roll_link").min() - 0.02)
    contacts = checks.foot_contacts(shipped)
    drift = shipped.body_pos_w.copy()
    drift[:, :, 0] += np.linspace(0.0, 0.5, shipped.num_frames)[:, None]  # the whole body skates forward
    slide, frame, _ = checks.single_support_slide(_replace(shipped, body_pos_w=drift), contacts)
    assert slide > 0.01 and frame >= 0


def test_checks_flag_the_com_off_its_support(shipped):
    contacts = checks.foot_contacts(shipped)
    feet = [shipped.body_names.index(f) for f in checks.FEET]
    leaning = shipped.body_pos_w.copy()
    others = [i for i in range(len(shipped.body_names)) if i not in feet]
    leaning[:, others, 1] += 0.5  # everything but the feet 0.5 m to the left
    margin = checks.support_margin(_replace(shipped, body_pos_w=leaning), contacts)
    assert margin.max() < 0.0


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


def test_inspect_without_opengl_still_writes_the_plots(tmp_path, shipped, monkeypatch, capsys, cfg):
    from robonaldo.motion import inspect

    def no_gl(width, height):
        raise inspect.RenderUnavailable("no OpenGL backend for offscreen rendering (test)")

    monkeypatch.setattr(inspect, "gl_context", no_gl)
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
    assert summary["ball_pos"] == list(OFFICIAL_BALL)


def test_inspect_rejects_a_bad_file_and_a_bad_ball(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, joint_pos=np.zeros((3, 29)))
    r = runner.invoke(app, ["motion", "inspect", str(bad)])
    assert r.exit_code == 1 and "missing keys" in r.output
    r = runner.invoke(app, ["motion", "inspect", str(bad), "--ball", "1,2"])
    assert r.exit_code == 2
