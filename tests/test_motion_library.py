"""MotionLibrary: lookup, start-frame sampling (beyondmimic-in-mjlab section 3.4), kick entry, the
anchor-relative reference (section 3.3), motion path resolution and the torch quaternion helpers."""

import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
import torch

from robonaldo.core.config import MotionCfg, packaged_group


def motion_cfg(name: str, **kw) -> MotionCfg:
    return dataclasses.replace(packaged_group("motion", "synth_kick", MotionCfg), name=name, **kw)
from robonaldo.core.rotations import (matrix_from_quat, quat_apply, quat_apply_inverse, quat_conj, quat_error_angle,
                            quat_from_axis_angle, quat_from_euler_xyz, quat_mul, rot6d, yaw_from_quat, yaw_quat)
from robonaldo.motion.format import MotionFormatError
from robonaldo.motion.kinematics import motion_from_trajectory
from robonaldo.motion.library import MotionLibrary
from robonaldo.motion.paths import cache_dir, load_motion, read_motion, resolve_motion_path
from robonaldo.sim.scene.g1 import joint_names

T = 500  # 11 bins
TRACKED = ["pelvis", "left_hip_roll_link", "left_knee_link", "left_ankle_roll_link", "right_hip_roll_link",
           "right_knee_link", "right_ankle_roll_link", "torso_link", "left_shoulder_roll_link", "left_elbow_link",
           "left_wrist_yaw_link", "right_shoulder_roll_link", "right_elbow_link", "right_wrist_yaw_link"]


@pytest.fixture(scope="module")
def motion():
    """A 10 s motion with changing heading, pitch and roll."""
    t = np.arange(T) / 50.0
    root_pos = np.stack([0.3 * t, 0.2 * np.sin(t), 0.75 + 0.02 * np.sin(3 * t)], axis=1)
    yaw, pitch, roll = 0.4 * np.sin(0.5 * t), 0.2 * np.sin(t), 0.1 * np.cos(2 * t)
    cy, sy, cp, sp, cr, sr = (f(a / 2) for a in (yaw, pitch, roll) for f in (np.cos, np.sin))
    root_quat = np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                          cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=1)
    joints = 0.3 * np.sin(np.outer(t, np.linspace(1, 3, len(joint_names()))))
    return motion_from_trajectory(root_pos, root_quat, joints, source="test")


def library(motion, **cfg):
    return MotionLibrary(motion, motion_cfg("test", **cfg), TRACKED, "torso_link")


def test_tracked_bodies_are_the_robot_config(cfg):
    assert cfg.robot.tracked_bodies == TRACKED and cfg.robot.anchor_body == "torso_link"


def test_lookup_is_batched_float32_and_indexes_the_tracked_bodies(motion):
    lib = library(motion)
    frames = torch.tensor([0, 7, 499, 7])
    assert lib.body_pos_w(frames).shape == (4, 14, 3) and lib.body_quat_w(frames).dtype == torch.float32
    i = motion.body_names.index("right_ankle_roll_link")
    np.testing.assert_allclose(lib.body_pos_w(frames)[:, 6].numpy(), motion.body_pos_w[[0, 7, 499, 7], i], atol=1e-6)
    np.testing.assert_allclose(lib.joint_vel(frames).numpy(), motion.joint_vel[[0, 7, 499, 7]], atol=1e-5)
    a = motion.body_names.index("torso_link")
    np.testing.assert_allclose(lib.anchor_quat_w(frames).numpy(), motion.body_quat_w[[0, 7, 499, 7], a], atol=1e-7)
    np.testing.assert_allclose(lib.body_lin_vel_w(frames)[:, 7].numpy(), motion.body_lin_vel_w[[0, 7, 499, 7], a],
                               atol=1e-5)


def test_bad_construction(motion):
    with pytest.raises(MotionFormatError, match=r"bodies \['nose'\] are not in the motion"):
        MotionLibrary(motion, motion_cfg("x"), ["pelvis", "nose"], "torso_link")
    with pytest.raises(MotionFormatError, match="50 Hz but one frame is consumed per control step of 0.01 s"):
        MotionLibrary(motion, motion_cfg("x"), TRACKED, "torso_link", dt=0.01)
    with pytest.raises(ValueError, match="motion.sampling='random'"):
        library(motion, sampling="random")


def test_ball_nominal_and_strike_frame(motion, tmp_path):
    """MotionLibrary.ball_nominal: the motion's ball (motion frame) as a float32 tensor [3] on the device,
    its radius and the strike frame; a motion without one says how to get it."""
    from robonaldo.motion.checks import kick_foot_ball_distance, set_ball_nominal

    with pytest.raises(MotionFormatError, match="has no ball_nominal; derive it with .*set_ball_nominal"):
        library(motion).ball_nominal
    placed = set_ball_nominal(dataclasses.replace(motion, strike_frame=321), 0.115)
    lib = library(placed)
    assert lib.ball_nominal.shape == (3,) and lib.ball_nominal.dtype == torch.float32
    np.testing.assert_allclose(lib.ball_nominal.numpy(), placed.ball_nominal, atol=1e-7)
    assert lib.ball_radius == 0.115 and lib.strike_frame == 321 and lib.ball_nominal[2].item() == pytest.approx(0.115)
    assert kick_foot_ball_distance(placed, placed.ball_nominal)[321] == pytest.approx(0.115, abs=1e-9)
    # a file without the field whose kick foot has no sole to touch a ball with: loads, without a ball
    odd = read_motion(dataclasses.replace(motion, kick_foot="torso_link").save(tmp_path / "odd.npz"))
    assert odd.ball_nominal is None and not odd.ball_nominal_derived
    with pytest.raises(MotionFormatError, match="has no ball_nominal"):
        library(odd).ball_radius


def test_shipped_motion_library_ball(cfg):
    lib = MotionLibrary(load_motion(cfg.motion), cfg.motion, cfg.robot.tracked_bodies, cfg.robot.anchor_body)
    assert lib.ball_nominal[2].item() == pytest.approx(cfg.scene.ball_radius) and lib.strike_frame == 265


# --- start-frame sampling -----------------------------------------------------------------------------

def test_start_and_uniform_modes(motion):
    g = torch.Generator().manual_seed(0)
    assert torch.equal(library(motion, sampling="start").sample_start(64, g), torch.zeros(64, dtype=torch.long))
    f = library(motion, sampling="uniform").sample_start(100_000, g)
    assert f.min() == 0 and f.max() == T - 1
    counts = torch.bincount(f // 50, minlength=10).float() / f.numel()  # 10 blocks of 50 frames
    assert torch.allclose(counts, torch.full((10,), 0.1), atol=0.005)
    # the failure-binned distribution samples nothing here, so it is not logged as the sampler's
    assert library(motion, sampling="uniform").metrics() == {} == library(motion, sampling="start").metrics()


def test_adaptive_without_failures_is_uniform_over_bins(motion):
    lib = library(motion)
    assert lib.num_bins == T // 50 + 1 == 11
    assert torch.allclose(lib.sampling_probabilities(), torch.full((11,), 1 / 11))
    m = lib.metrics()
    assert m["sampling_entropy"] == pytest.approx(1.0) and m["sampling_top1_prob"] == pytest.approx(1 / 11)


def test_failure_accounting_and_ema(motion):
    lib = library(motion)
    lib.record_failures(torch.tensor([0, 45, 46, 499, 250]))  # bins (f * 11) // 500 = 0, 0, 1, 10, 5
    assert torch.equal(lib.bin_failed_count, torch.zeros(11))  # folded in only by update()
    lib.update()
    alpha = lib.cfg.adaptive_alpha
    expect = torch.zeros(11)
    expect[[0, 1, 5, 10]] = torch.tensor([2.0, 1.0, 1.0, 1.0]) * alpha
    assert torch.allclose(lib.bin_failed_count, expect)
    lib.update()  # no new failures: decay only
    assert torch.allclose(lib.bin_failed_count, expect * (1 - alpha))


def test_adaptive_frequencies_follow_failures(motion):
    """Failures concentrated in bin 3 -> bin 3 is sampled most, at the computed probability."""
    lib = library(motion)
    lib.record_failures(torch.full((2000,), 3 * T // 11 + 5))
    lib.record_failures(torch.full((500,), 8 * T // 11 + 5))
    lib.update()
    b = lib.num_bins
    failed = torch.zeros(b)
    failed[3], failed[8] = 2000 * lib.cfg.adaptive_alpha, 500 * lib.cfg.adaptive_alpha
    p = failed + lib.cfg.adaptive_uniform_ratio / b
    p /= p.sum()
    assert torch.allclose(lib.sampling_probabilities(), p, atol=1e-6)
    n = 200_000
    g = torch.Generator().manual_seed(1)
    freq = torch.bincount(lib.sample_bins(n, g), minlength=b).float() / n
    assert torch.all((freq - p).abs() < 4 * torch.sqrt(p * (1 - p) / n) + 1e-4)
    assert freq.argmax() == 3
    frames = lib.sample_start(n, g)
    assert frames.min() >= 0 and frames.max() <= T - 1
    lo, hi = 3 * (T - 1) / b, 4 * (T - 1) / b  # bin 3's frames: long((3 + U) / B * (T - 1))
    share = ((frames >= math.floor(lo)) & (frames < hi)).float().mean()
    assert share == pytest.approx(p[3].item(), abs=0.01)
    m = lib.metrics()
    assert m["sampling_top1_bin"] == pytest.approx(3 / 11) and m["sampling_top1_prob"] == pytest.approx(p[3].item())
    assert 0 < m["sampling_entropy"] < 1


def test_metrics_are_device_tensors_computed_once_per_distribution(motion):
    """The env logs them on every step with resets: tensors (no host sync on a GPU), recomputed only when the
    sampling distribution changes."""
    lib = library(motion)
    m = lib.metrics()
    assert all(isinstance(v, torch.Tensor) and v.dim() == 0 for v in m.values())
    assert lib.metrics() is m
    lib.record_failures(torch.full((100,), 3 * T // 11 + 5))
    lib.update()
    m2 = lib.metrics()
    assert m2 is not m and m2["sampling_top1_bin"] == pytest.approx(3 / 11) and m2["sampling_entropy"] < m["sampling_entropy"]


def test_adaptive_frame_of_a_bin(motion):
    """frame = long((bin + U) / B * (T - 1)): with all mass on the last bin, frames span
    [floor(10 * 499 / 11), 498]; the last frame is never a start."""
    lib = library(motion, adaptive_uniform_ratio=0.0)
    lib.record_failures(torch.full((100,), T - 1))
    lib.update()
    f = lib.sample_start(50_000, torch.Generator().manual_seed(4))
    assert f.min() == math.floor(10 * (T - 1) / 11) == 453 and f.max() == T - 2


def test_adaptive_kernel_raises_the_bins_before_a_failure(motion):
    lib = library(motion, adaptive_kernel_size=3, adaptive_lambda=0.5)
    lib.record_failures(torch.full((1000,), 5 * T // 11 + 5))
    lib.update()
    w = np.array([1.0, 0.5, 0.25]) / 1.75
    raw = lib.bin_failed_count.numpy().astype(np.float64) + lib.cfg.adaptive_uniform_ratio / 11
    padded = np.r_[raw, raw[-1], raw[-1]]
    expect = np.array([w @ padded[i:i + 3] for i in range(11)])
    expect /= expect.sum()
    p = lib.sampling_probabilities().numpy()
    np.testing.assert_allclose(p, expect, rtol=1e-5)
    assert p[3] > p[2] and p[4] > p[3] and p[5] > p[4] and p[6] < p[3]  # non-causal


# --- Stage 3 kick entry -------------------------------------------------------------------------------

def test_kick_entry_window(motion):
    lib = library(motion)
    g = torch.Generator().manual_seed(2)
    f = lib.sample_kick_entry(10_000, 240, 10, g)
    assert f.min() == 230 and f.max() == 250
    assert len(torch.unique(f)) == 21
    assert lib.sample_kick_entry(1000, T - 3, 10, g).max() == T - 1
    assert lib.sample_kick_entry(1000, 2, 10, g).min() == 0
    with pytest.raises(ValueError, match="tau_kick=-1 is outside"):
        lib.sample_kick_entry(4, -1, 10, g)


# --- anchor-relative reference ------------------------------------------------------------------------

def rot_z(a):
    return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])


def qz(a):
    return np.array([np.cos(a / 2), 0.0, 0.0, np.sin(a / 2)])


def np_quat_mul(a, b):
    return quat_mul(torch.tensor(np.array(a)), torch.tensor(np.array(b))).numpy()


def test_relative_poses_re_anchor_a_yawed_shifted_reference(motion):
    """Robot anchor = reference anchor turned by a known yaw and moved: the relative reference is the
    reference pose rotated by that yaw about its anchor, with the anchor at the robot's xy and the
    reference's height."""
    lib = library(motion)
    frames = torch.tensor([10, 200, 333])
    yaws = np.array([0.7, -2.5, 3.0])
    shift = np.array([[1.0, -2.0, 0.3], [-0.5, 0.4, -0.1], [3.0, 3.0, 0.0]])
    ref_pos = motion.body_pos_w[frames.numpy()][:, [motion.body_names.index(b) for b in TRACKED]]
    ref_quat = motion.body_quat_w[frames.numpy()][:, [motion.body_names.index(b) for b in TRACKED]]
    anchor = TRACKED.index("torso_link")
    rob_pos = np.stack([rot_z(y) @ ref_pos[i, anchor] for i, y in enumerate(yaws)]) + shift
    rob_quat = np.stack([np_quat_mul(qz(y), ref_quat[i, anchor]) for i, y in enumerate(yaws)])
    pos, quat = lib.relative_body_poses(frames, torch.tensor(rob_pos, dtype=torch.float32),
                                        torch.tensor(rob_quat, dtype=torch.float32))
    for i, y in enumerate(yaws):
        origin = np.r_[rob_pos[i, :2], ref_pos[i, anchor, 2]]
        expect = origin + (ref_pos[i] - ref_pos[i, anchor]) @ rot_z(y).T
        np.testing.assert_allclose(pos[i].numpy(), expect, atol=1e-6)
        expect_q = np_quat_mul(np.broadcast_to(qz(y), ref_quat[i].shape), ref_quat[i])
        np.testing.assert_allclose(np.abs((quat[i].numpy() * expect_q).sum(-1)), 1.0, atol=1e-6)
    np.testing.assert_allclose(pos[:, anchor, :2].numpy(), rob_pos[:, :2], atol=1e-6)


def test_relative_poses_keep_a_pitch_difference(motion):
    """A pure pitch between robot and reference anchors is not removed: the relative reference keeps the
    reference's pitch (only the heading is re-anchored)."""
    lib = library(motion)
    frames = torch.tensor([50, 400])
    ref_anchor_quat = lib.anchor_quat_w(frames).double()
    pitch = quat_from_axis_angle(torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64), torch.tensor(0.3,
                                                                                                dtype=torch.float64))
    rob_quat = quat_mul(pitch.expand_as(ref_anchor_quat), ref_anchor_quat)
    rob_pos = lib.anchor_pos_w(frames) + torch.tensor([0.5, -0.2, 0.0])
    pos, quat = lib.relative_body_poses(frames, rob_pos, rob_quat.float())
    a = TRACKED.index("torso_link")
    ref_q = lib.body_quat_w(frames)
    assert torch.allclose((quat * ref_q).sum(-1).abs(), torch.ones(2, 14), atol=1e-6)  # unchanged
    angle = 2 * torch.acos((quat[:, a].double() * rob_quat).sum(-1).abs().clamp(max=1.0))
    assert torch.allclose(angle, torch.full((2,), 0.3, dtype=torch.float64), atol=1e-5)
    assert torch.allclose(pos - lib.body_pos_w(frames), torch.tensor([0.5, -0.2, 0.0]).expand(2, 14, 3), atol=1e-6)


# --- quaternion helpers -------------------------------------------------------------------------------

def test_quaternion_helpers():
    g = torch.Generator().manual_seed(3)
    q = torch.randn(64, 4, generator=g, dtype=torch.float64)
    q /= q.norm(dim=-1, keepdim=True)
    v = torch.randn(64, 3, generator=g, dtype=torch.float64)
    rotated = quat_mul(quat_mul(q, torch.cat([torch.zeros(64, 1, dtype=q.dtype), v], -1)), quat_conj(q))[:, 1:]
    assert torch.allclose(quat_apply(q, v), rotated, atol=1e-12)
    yaw = yaw_from_quat(q)
    z = torch.tensor([0.0, 0.0, 1.0], dtype=q.dtype).expand(64, 3)
    assert torch.allclose(yaw_quat(q), quat_from_axis_angle(z, yaw), atol=1e-12)
    # the heading of the rotated x axis is the yaw when roll = pitch = 0
    yq = yaw_quat(q)
    x = quat_apply(yq, torch.tensor([1.0, 0.0, 0.0], dtype=q.dtype).expand(64, 3))
    assert torch.allclose(torch.atan2(x[:, 1], x[:, 0]), yaw, atol=1e-12)
    # yaw of yaw_quat(q)^-1 * q is zero: the rest is roll/pitch only
    assert torch.allclose(yaw_from_quat(quat_mul(quat_conj(yq), q)), torch.zeros(64, dtype=q.dtype), atol=1e-9)


def test_euler_matrix_6d_and_error_angle():
    g = torch.Generator().manual_seed(5)
    rpy = torch.rand(32, 3, generator=g, dtype=torch.float64) * 2 - 1
    axis = lambda i: torch.eye(3, dtype=torch.float64)[i].expand(32, 3)  # noqa: E731
    q = quat_from_euler_xyz(rpy[:, 0], rpy[:, 1], rpy[:, 2])
    expect = quat_mul(quat_mul(quat_from_axis_angle(axis(2), rpy[:, 2]), quat_from_axis_angle(axis(1), rpy[:, 1])),
                      quat_from_axis_angle(axis(0), rpy[:, 0]))
    assert torch.allclose(q, expect, atol=1e-12)
    v = torch.randn(32, 3, generator=g, dtype=torch.float64)
    r = matrix_from_quat(q)
    assert torch.allclose((r @ v[..., None])[..., 0], quat_apply(q, v), atol=1e-12)
    assert torch.allclose(quat_apply_inverse(q, quat_apply(q, v)), v, atol=1e-12)
    assert torch.allclose(rot6d(q), r[..., :2].reshape(32, 6), atol=0)
    assert torch.allclose(rot6d(q)[:, [0, 2, 4]], quat_apply(q, axis(0)), atol=1e-12)  # first column
    d = quat_from_axis_angle(axis(1), torch.full((32,), 0.4, dtype=torch.float64))
    assert torch.allclose(quat_error_angle(q, quat_mul(q, d)), torch.full((32,), 0.4, dtype=torch.float64))
    assert torch.allclose(quat_error_angle(q, -q), torch.zeros(32, dtype=torch.float64), atol=1e-7)


# --- motion paths -------------------------------------------------------------------------------------

def test_cache_dir(monkeypatch, tmp_path):
    monkeypatch.setenv("ROBONALDO_CACHE", str(tmp_path))
    assert cache_dir() == tmp_path
    monkeypatch.delenv("ROBONALDO_CACHE")
    assert cache_dir() == Path.home() / ".cache" / "robonaldo"


def test_resolve_order_file_packaged_cache(monkeypatch, tmp_path, motion):
    monkeypatch.setenv("ROBONALDO_CACHE", str(tmp_path / "cache"))
    name = "zz_test_only_motion"
    with pytest.raises(MotionFormatError, match=rf"motion '{name}' not found; searched .*data/{name}.npz, "
                                                rf".*cache/motions/{name}.npz.*robonaldo motion synth"):
        resolve_motion_path(MotionCfg(name=name))
    cached = motion.save(tmp_path / "cache" / "motions" / f"{name}.npz")
    assert resolve_motion_path(MotionCfg(name=name)) == cached
    packaged = motion.save(tmp_path / "pkg" / f"{name}.npz")
    monkeypatch.setattr("robonaldo.motion.paths.packaged_motion_path", lambda n: packaged)
    assert resolve_motion_path(MotionCfg(name=name)) == packaged  # packaged before cached
    explicit = motion.save(tmp_path / "explicit.npz")
    assert resolve_motion_path(MotionCfg(name=name, file=str(explicit))) == explicit
    assert load_motion(MotionCfg(name=name, file=str(explicit))).num_frames == T
    with pytest.raises(MotionFormatError, match="motion.file=.*missing.npz does not exist"):
        resolve_motion_path(MotionCfg(name=name, file=str(tmp_path / "missing.npz")))


def test_packaged_motion_data_is_declared():
    pyproject = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    assert "data/*.npz" in pyproject["tool"]["setuptools"]["package-data"]["robonaldo.motion"]


def test_lookup_gives_every_array_and_the_same_relative_poses(motion):
    """One gather for all arrays: each equals its own lookup, and the relative poses of a lookup equal those of
    the frames."""
    from robonaldo.motion.format import ARRAYS

    lib = library(motion)
    frames = torch.tensor([0, 7, 7, 499, 250])
    frame = lib.lookup(frames)
    assert sorted(frame) == sorted(ARRAYS)
    for k in ARRAYS:
        assert torch.equal(frame[k], getattr(lib, k)(frames)), k
    turn = torch.tensor(qz(0.8), dtype=torch.float32).expand(5, 4)
    rob_pos, rob_quat = lib.anchor_pos_w(frames) + 0.3, quat_mul(turn, lib.anchor_quat_w(frames))
    for got, want in zip(lib.relative_body_poses_of(frame, rob_pos, rob_quat),
                         lib.relative_body_poses(frames, rob_pos, rob_quat)):
        assert torch.equal(got, want)
