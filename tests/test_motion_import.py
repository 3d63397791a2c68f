"""Motion import (official npz, retargeted CSV), resampling, malformed inputs, fetch and the CLI."""

import numpy as np
import pytest
from typer.testing import CliRunner

from robonaldo.cli.commands import app, motion_defaults
from robonaldo.core.config import MotionCfg
from robonaldo.motion import checks
from robonaldo.motion.fetch import OFFICIAL_SHA256, MotionFetchError, fetch_official_motion
from robonaldo.motion.format import ARRAYS, Motion, MotionFormatError
from robonaldo.motion.importer import (import_csv, import_motion, import_npz, mujoco_from, slerp,
                                       yaw_of)
from robonaldo.motion.kinematics import motion_from_trajectory
from robonaldo.motion.paths import read_motion, resolve_motion_path
from robonaldo.sim.scene.g1 import body_names, joint_names
from tests.conftest import MJ_FROM_IL, MJB_FROM_ILB, REFERENCE, require

NPZ = REFERENCE / "motions" / "right_kick.npz"
CSV = REFERENCE / "motions" / "right_kick_reference.csv"
runner = CliRunner()


def rot_z(a):
    return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="module")
def official():
    d = motion_defaults()  # what `robonaldo motion import` labels by default
    return import_npz(require(NPZ), "isaaclab", tau_kick=d["tau_kick"], **d["import"])


@pytest.fixture(scope="module")
def official_csv():
    return import_csv(require(CSV), "isaaclab", fps=50)


@pytest.fixture(scope="module")
def csv_rows():
    return np.loadtxt(require(CSV), delimiter=",")


@pytest.fixture(scope="module")
def synthetic_motion():
    """A short motion through the project's G1, facing +60 deg, away from the origin."""
    t = np.arange(20) / 50.0
    root_pos = np.stack([0.3 + 0.2 * t, -0.4 + 0.1 * t, 0.75 + 0.01 * np.sin(6 * t)], axis=1)
    yaw = np.radians(60.0) + 0.3 * t
    root_quat = np.stack([np.cos(yaw / 2), 0 * t, 0 * t, np.sin(yaw / 2)], axis=1)
    joints = 0.3 * np.sin(np.outer(2 * t + 0.5, np.linspace(1, 2, len(joint_names()))))
    return motion_from_trajectory(root_pos, root_quat, joints, source="synthetic")


def write_official_like(path, motion, **override):
    """``motion`` saved like the official npz: Isaac Lab orders, no names, fps [50]."""
    jperm, bperm = np.array(MJ_FROM_IL), np.array(MJB_FROM_ILB)
    arrays = {}
    for k in ARRAYS:
        a = getattr(motion, k)
        il = np.empty_like(a)
        il[:, jperm if k.startswith("joint") else bperm] = a
        arrays[k] = il.astype(np.float32)
    arrays["fps"] = np.array([50.0], dtype=np.float32)
    arrays.update(override)
    np.savez(path, **{k: v for k, v in arrays.items() if v is not None})
    return path


# --- orders and the official npz ----------------------------------------------------------------------

def test_isaaclab_order_from_the_tree_matches_the_reference_permutations():
    jperm, bperm = mujoco_from("isaaclab")
    assert list(jperm) == MJ_FROM_IL and list(bperm) == MJB_FROM_ILB


def test_official_npz_import_matches_source_by_fk_and_faces_x(official):
    z = np.load(NPZ)
    m = official.motion
    assert m.num_frames == 612 and m.fps == 50 and m.source == "right_kick.npz"
    assert official.fk_error_m < 1e-4
    np.testing.assert_allclose(m.joint_pos, z["joint_pos"][:, MJ_FROM_IL], atol=1e-6)
    # re-orientation, recomputed here with a rotation matrix: pelvis to x=y=0, minus the start yaw, z kept
    src = z["body_pos_w"][:, MJB_FROM_ILB].astype(np.float64)
    psi = yaw_of(z["body_quat_w"][0, 0].astype(np.float64))
    assert np.degrees(psi) == pytest.approx(official.source_heading_deg)
    expect = (src - src[0, 0] * [1, 1, 0]) @ rot_z(-psi).T
    np.testing.assert_allclose(m.body_pos_w, expect, atol=1e-4)
    assert np.allclose(m.body_pos_w[0, 0, :2], 0.0) and abs(yaw_of(m.body_quat_w[0, 0])) < 1e-6
    assert m.body_pos_w[-1, 0, 0] > 1.5  # it walks forward, now along +x


def test_official_npz_metadata(official):
    m = official.motion
    # official-robonaldo-code.md section 8: right-ankle speed peak at frame 265, 6.72 m/s (Isaac Lab's
    # velocities; ours are finite differences of the same poses)
    assert m.strike_frame == 265 and official.peak_foot_speed == pytest.approx(6.72, abs=0.1)
    assert m.tau_kick == motion_defaults()["tau_kick"] == 240 and m.kick_foot == "right_ankle_roll_link"


def test_official_npz_soft_limit_violations(official):
    """The official kick leaves the soft ranges of the joint-limit reward (factor 0.9) in 13 frames: waist pitch
    up to 0.504 rad against a soft limit of 0.468; inside the hard ranges."""
    assert official.soft_limit_factor == motion_defaults()["import"]["soft_limit_factor"] == 0.9
    assert official.soft_limit_frames == 13 and official.soft_limit_worst == "waist_pitch_joint"
    assert official.soft_limit_excess == pytest.approx(0.0362, abs=5e-4)
    assert "soft joint limits (x0.9): 13 frames outside, worst waist_pitch_joint +0.0362 rad" in official.summary()
    assert (checks.joint_range_excess(official.motion) == 0).all()
    wider = import_npz(require(NPZ), "isaaclab", soft_limit_factor=0.99)
    assert wider.soft_limit_frames == 0 and "soft joint limits (x0.99): none outside" in wider.summary()


def test_official_npz_ball_nominal_touches_the_kick_foot_at_the_strike(official, tmp_path):
    """The imported kick carries its ball: on the floor, touching the right foot's sole at frame 265, ahead of
    it along its travel (conf's (1.0, -0.2) is 0.29 m from the ankle there). Saved and loaded with the file."""
    m = official.motion
    r = motion_defaults()["import"]["ball_radius"]
    assert m.ball_radius == r and m.ball_nominal[2] == pytest.approx(r)
    gap = checks.kick_foot_ball_distance(m, m.ball_nominal) - r
    assert abs(gap[m.strike_frame]) < 0.01 and gap[:m.strike_frame].min() > 0.05
    k = m.body_names.index(m.kick_foot)
    ankle, v = m.body_pos_w[m.strike_frame, k], m.body_lin_vel_w[m.strike_frame, k]
    assert (m.ball_nominal - ankle) @ v > 0 and 0.1 < np.linalg.norm(m.ball_nominal - ankle) < 0.3
    assert any(line.startswith("ball nominal: (") for line in official.summary())
    again = Motion.load(m.save(tmp_path / "k.npz"))
    np.testing.assert_array_equal(again.ball_nominal, m.ball_nominal)
    assert again.ball_radius == r and not again.ball_nominal_derived


def test_a_file_without_ball_nominal_gets_it_on_load(official, tmp_path):
    path = official.motion.save(tmp_path / "new.npz")
    with np.load(path) as z:
        old = {k: z[k] for k in z.files if k not in ("ball_nominal", "ball_radius")}
    np.savez(tmp_path / "old.npz", **old)
    m = read_motion(tmp_path / "old.npz")
    assert m.ball_nominal_derived and m.ball_radius == 0.115  # the scene schema's ball
    np.testing.assert_allclose(m.ball_nominal, official.motion.ball_nominal, atol=1e-5)  # float32 poses


def test_ball_nominal_must_be_complete_and_finite(official):
    import dataclasses

    with pytest.raises(MotionFormatError, match="ball_nominal and ball_radius go together"):
        dataclasses.replace(official.motion, ball_radius=None).validate()
    with pytest.raises(MotionFormatError, match="ball_nominal must be 3 finite numbers"):
        dataclasses.replace(official.motion, ball_nominal=np.array([1.0, np.nan, 0.1])).validate()
    with pytest.raises(MotionFormatError, match="ball_radius must be a positive length"):
        dataclasses.replace(official.motion, ball_radius=0.0).validate()


def test_wrong_order_fails_the_fk_check():
    with pytest.raises(MotionFormatError, match=r"not in 'mujoco' order \(try --order isaaclab\)"):
        import_npz(require(NPZ), "mujoco")


def test_tau_kick_beyond_the_clip_is_unknown(tmp_path, synthetic_motion):
    path = write_official_like(tmp_path / "short.npz", synthetic_motion)
    assert import_npz(path, tau_kick=240).motion.tau_kick == -1  # 240 >= 20 frames
    assert import_npz(path, tau_kick=None).motion.tau_kick == -1  # not labelled
    assert import_npz(path, tau_kick=5).motion.tau_kick == 5


def test_synthetic_official_like_round_trip(tmp_path, synthetic_motion):
    r = import_npz(write_official_like(tmp_path / "s.npz", synthetic_motion))
    assert r.fk_error_m < 1e-5 and r.source_heading_deg == pytest.approx(60.0)
    np.testing.assert_allclose(r.motion.joint_pos, synthetic_motion.joint_pos, atol=1e-6)


# --- CSV ----------------------------------------------------------------------------------------------

def test_official_csv_equals_npz_up_to_a_mirrored_root_path(official, official_csv):
    """Measured (official-robonaldo-code.md section 8): the CSV root is the npz root with y negated and
    its orientation turned 180 deg about z. After re-orientation joints, orientations and heights agree
    and the body poses relative to the pelvis agree; the pelvis xy path is reflected (det -1)."""
    a, b = official.motion, official_csv.motion
    assert b.num_frames == a.num_frames and b.source == "right_kick_reference.csv"
    assert official_csv.source_heading_deg == pytest.approx(official.source_heading_deg - 180.0, abs=1e-4)
    np.testing.assert_allclose(b.joint_pos, a.joint_pos, atol=1e-6)
    np.testing.assert_allclose(np.abs((b.body_quat_w * a.body_quat_w).sum(-1)), 1.0, atol=1e-6)
    np.testing.assert_allclose(b.body_pos_w[..., 2], a.body_pos_w[..., 2], atol=1e-6)
    rel = lambda m: m.body_pos_w - m.body_pos_w[:, :1]  # noqa: E731
    np.testing.assert_allclose(rel(b), rel(a), atol=1e-6)
    psi = np.radians(official.source_heading_deg)
    reflect = rot_z(-psi) @ np.diag([-1.0, 1.0, 1.0]) @ rot_z(psi)
    np.testing.assert_allclose(b.body_pos_w[:, 0], a.body_pos_w[:, 0] @ reflect.T, atol=1e-6)
    assert np.abs(b.body_pos_w[:, 0, :2] - a.body_pos_w[:, 0, :2]).max() > 0.1  # not the same path
    assert b.strike_frame == a.strike_frame


def test_csv_root_path_makes_stance_feet_slide(official, official_csv):
    """Which of the two is physical: the npz's stance feet stay put, the CSV's slide."""
    def p90_stance_speed(m):
        out = []
        for foot in ("left_ankle_roll_link", "right_ankle_roll_link"):
            i = m.body_names.index(foot)
            stance = m.body_pos_w[:, i, 2] < m.body_pos_w[:, i, 2].min() + 0.02
            out.append(np.percentile(np.linalg.norm(m.body_lin_vel_w[stance, i, :2], axis=-1), 90))
        return max(out)

    assert p90_stance_speed(official.motion) < 0.05 < 0.1 < p90_stance_speed(official_csv.motion)


def test_csv_at_30hz_is_resampled_to_50hz(tmp_path, csv_rows):
    rows = csv_rows[:61]  # 61 rows labelled 30 Hz: 2 s
    np.savetxt(tmp_path / "k30.csv", rows, delimiter=",")
    m = import_csv(tmp_path / "k30.csv", "isaaclab", fps=30).motion
    assert m.num_frames == len(np.arange(0.0, 2.0, 1 / 50)) == 100  # endpoint excluded
    src = rows[:, 7:][:, MJ_FROM_IL]
    # output frame k is at input phase 0.6 k: frame 5m = row 3m, others lerp between neighbours
    np.testing.assert_allclose(m.joint_pos[::5], src[:-1:3], atol=1e-9)
    k = np.arange(100)
    i0, a = np.floor(0.6 * k + 1e-9).astype(int), (0.6 * k + 1e-9) % 1.0
    np.testing.assert_allclose(m.joint_pos, src[i0] + a[:, None] * (src[i0 + 1] - src[i0]), atol=1e-6)


def test_csv_at_10hz_reconstructs_the_50hz_keyframes(tmp_path, csv_rows, official_csv):
    np.savetxt(tmp_path / "k10.csv", csv_rows[::5], delimiter=",")
    m = import_csv(tmp_path / "k10.csv", "isaaclab", fps=10).motion
    ref = official_csv.motion
    assert m.num_frames == 610  # (123 - 1) / 10 s at 50 Hz, endpoint excluded
    np.testing.assert_allclose(m.joint_pos[::5], ref.joint_pos[:610:5], atol=1e-9)
    np.testing.assert_allclose(m.body_pos_w[::5], ref.body_pos_w[:610:5], atol=1e-9)
    np.testing.assert_allclose(np.abs((m.body_quat_w[::5] * ref.body_quat_w[:610:5]).sum(-1)), 1.0, atol=1e-9)


def test_csv_order_mujoco_keeps_columns_and_a_wrong_order_is_refused(tmp_path):
    order_il = import_csv(require(CSV), "isaaclab", fps=50).motion.joint_pos
    # the same file with its joint columns in MuJoCo order imports to the same motion with --order mujoco
    raw = np.loadtxt(require(CSV), delimiter=",")
    np.savetxt(tmp_path / "mj.csv", np.concatenate([raw[:, :7], raw[:, 7:][:, MJ_FROM_IL]], axis=1), delimiter=",")
    np.testing.assert_allclose(import_csv(tmp_path / "mj.csv", "mujoco", fps=50).motion.joint_pos, order_il)
    # the breadth-first file read as MuJoCo order leaves the joint limits: refused with the likely fix
    with pytest.raises(MotionFormatError, match=r"of 612 frames leave the hard joint limits in 'mujoco' order; in "
                                                r"'isaaclab' order 0 do: .*try --order isaaclab"):
        import_csv(require(CSV), "mujoco", fps=50)


def test_a_csv_needs_its_frame_rate():
    with pytest.raises(MotionFormatError, match="a CSV does not say its frame rate; pass --fps"):
        import_csv(require(CSV), "isaaclab")


def test_slerp_interpolates_the_angle():
    qz = lambda a: np.array([[np.cos(a / 2), 0, 0, np.sin(a / 2)]])  # noqa: E731
    q = slerp(qz(0.2), qz(1.4), np.array([0.25]))
    np.testing.assert_allclose(q, qz(0.5), atol=1e-12)
    np.testing.assert_allclose(slerp(qz(0.2), -qz(1.4), np.array([0.5])), qz(0.8), atol=1e-12)  # shortest arc


# --- malformed inputs ---------------------------------------------------------------------------------

@pytest.mark.parametrize("override,match", [
    ({"body_quat_w": None}, r"missing keys \['body_quat_w'\]"),
    ({"joint_pos": np.zeros((20, 28), np.float32)}, r"joint_pos has shape \(20, 28\), expected \(20, 29\)"),
    ({"fps": np.array([30.0], np.float32)}, "fps is 30"),
])
def test_malformed_npz(tmp_path, synthetic_motion, override, match):
    with pytest.raises(MotionFormatError, match=match):
        import_npz(write_official_like(tmp_path / "bad.npz", synthetic_motion, **override))


def test_npz_with_nan(tmp_path, synthetic_motion):
    jp = synthetic_motion.joint_pos.astype(np.float32)[:, np.argsort(MJ_FROM_IL)].copy()
    jp[7, 3] = np.nan
    with pytest.raises(MotionFormatError, match="joint_pos has 1 non-finite values"):
        import_npz(write_official_like(tmp_path / "nan.npz", synthetic_motion, joint_pos=jp))


def test_malformed_csv(tmp_path):
    good = np.tile(np.r_[0, 0, 0.75, 0, 0, 0, 1, np.zeros(29)], (5, 1))
    cases = {"cols.csv": (good[:, :35], "35 columns, expected 36 columns"),
             "nan.csv": (np.where(np.arange(36) == 9, np.nan, good),
                         r"non-finite values \(first at row 1, column 10\)"),
             "quat.csv": (np.where((np.arange(36) >= 3) & (np.arange(36) < 7), 0.0, good), "quaternion"),
             "one.csv": (good[:1], "at least 2 rows")}
    for name, (rows, match) in cases.items():
        np.savetxt(tmp_path / name, rows, delimiter=",")
        with pytest.raises(MotionFormatError, match=match):
            import_csv(tmp_path / name)
    (tmp_path / "header.csv").write_text("x,y,z\n" + "\n".join(",".join(["0"] * 36) for _ in range(3)))
    with pytest.raises(MotionFormatError, match="not a numeric CSV"):
        import_csv(tmp_path / "header.csv")


def test_missing_file_bad_suffix_bad_order_and_fps_on_npz(tmp_path):
    with pytest.raises(MotionFormatError, match="no such file"):
        import_motion(tmp_path / "nope.csv")
    (tmp_path / "m.bvh").write_text("")
    with pytest.raises(MotionFormatError, match=r"unknown motion file type '.bvh'"):
        import_motion(tmp_path / "m.bvh")
    with pytest.raises(MotionFormatError, match="unknown order 'bfs'; valid: isaaclab, mujoco"):
        import_motion(tmp_path / "nope.csv", order="bfs")
    with pytest.raises(MotionFormatError, match="--fps is the frame rate of a CSV"):
        import_motion(tmp_path / "nope.npz", fps=30)


# --- CLI ----------------------------------------------------------------------------------------------

def test_cli_import_writes_a_loadable_motion(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBONALDO_CACHE", str(tmp_path / "cache"))
    r = runner.invoke(app, ["motion", "import", str(require(NPZ)), "--order", "isaaclab", "--name", "kick"])
    assert r.exit_code == 0, r.output
    assert "frames: 612" in r.output and "strike frame: 265" in r.output and "FK body position error" in r.output
    assert "soft joint limits (x0.9): 13 frames outside, worst waist_pitch_joint" in r.output
    assert "ball nominal: (" in r.output
    m = Motion.load(tmp_path / "cache" / "motions" / "kick.npz")
    assert m.source == "right_kick.npz" and m.strike_frame == 265 and m.tau_kick == 240
    assert m.ball_nominal is not None and not m.ball_nominal_derived
    assert resolve_motion_path(MotionCfg(name="kick")) == tmp_path / "cache" / "motions" / "kick.npz"


def test_cli_import_errors_exit_1_without_traceback(tmp_path):
    r = runner.invoke(app, ["motion", "import", str(require(NPZ)), "--order", "mujoco",
                            "--out", str(tmp_path / "x.npz")])
    assert r.exit_code == 1 and "try --order isaaclab" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "x.npz").exists()
    r = runner.invoke(app, ["motion", "import", str(tmp_path / "missing.csv")])
    assert r.exit_code == 1 and "no such file" in r.output


# --- fetch --------------------------------------------------------------------------------------------

def test_fetch_file_url_into_cache_then_resolve(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBONALDO_CACHE", str(tmp_path))
    path, report = fetch_official_motion(require(NPZ).as_uri())
    assert path == tmp_path / "motions" / "right_kick.npz" and report.fk_error_m < 1e-4
    assert resolve_motion_path(MotionCfg(name="right_kick")) == path
    assert sorted(p.name for p in path.parent.iterdir()) == ["right_kick.npz"]  # no temporaries left


def test_fetch_checksum_mismatch_or_failure_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBONALDO_CACHE", str(tmp_path))
    with pytest.raises(MotionFetchError, match="does not match the expected"):
        fetch_official_motion(require(NPZ).as_uri(), sha256="0" * 64)
    with pytest.raises(MotionFetchError, match="download of .* failed"):
        fetch_official_motion((tmp_path / "absent.npz").as_uri(), sha256=OFFICIAL_SHA256)
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []
    with pytest.raises(MotionFormatError, match="robonaldo motion fetch"):
        resolve_motion_path(MotionCfg(name="right_kick"))


def test_cli_fetch(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBONALDO_CACHE", str(tmp_path))
    r = runner.invoke(app, ["motion", "fetch", "--url", require(NPZ).as_uri()])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "motions" / "right_kick.npz").is_file() and "strike frame: 265" in r.output
    r = runner.invoke(app, ["motion", "fetch", "--url", NPZ.as_uri(), "--sha256", "ab" * 32])
    assert r.exit_code == 1 and "sha256" in r.output and "Traceback" not in r.output


def test_body_and_joint_names_are_the_mujoco_order(official):
    assert official.motion.joint_names == joint_names() and official.motion.body_names == body_names()
