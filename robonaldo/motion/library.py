"""The reference motion on the training device: batched per-world frame lookup, start-frame sampling
(BeyondMimic uniform / start / failure-binned adaptive), Stage 3 kick-entry sampling and the
anchor-relative reference (beyondmimic-in-mjlab.md sections 3.3-3.4; paper appendix "Heuristic planner").

Positions are in the motion's own frame (pelvis starting at x = y = 0); the environment adds its
world origins. Every lookup takes a LongTensor of frames [N], one per world, each in [0, T).
"""

from __future__ import annotations

import math
from typing import Optional

import torch
import torch.nn.functional as F
from torch import Tensor

from robonaldo.core.config import MotionCfg
from robonaldo.core.rotations import quat_apply_z, quat_conj, quat_mul, quat_mul_z, yaw_quat
from robonaldo.motion.format import ARRAYS, Motion, MotionFormatError
from robonaldo.core.streams import as_stream

SAMPLING_MODES = ("adaptive", "uniform", "start")


class MotionLibrary:
    def __init__(self, motion: Motion, cfg: MotionCfg, tracked_bodies: list[str], anchor_body: str,
                 device: str | torch.device = "cpu", dt: float = 0.02):
        if abs(motion.fps * dt - 1.0) > 1e-6:
            raise MotionFormatError(f"motion {motion.source!r} is at {motion.fps:g} Hz but one frame is consumed "
                                    f"per control step of {dt} s; import it at {1 / dt:g} Hz")
        unknown = [b for b in (*tracked_bodies, anchor_body) if b not in motion.body_names]
        if unknown:
            raise MotionFormatError(f"bodies {unknown} are not in the motion; valid: {motion.body_names}")
        if cfg.sampling not in SAMPLING_MODES:
            raise ValueError(f"motion.sampling={cfg.sampling!r}; valid: {', '.join(SAMPLING_MODES)}")
        self.cfg, self.device = cfg, torch.device(device)
        self.tracked_bodies, self.anchor_body = list(tracked_bodies), anchor_body
        self.num_frames = motion.num_frames
        # contiguous: a numpy fancy-indexed array arrives transposed, and indexing that layout is ~1000x slower
        tensor = lambda a: torch.as_tensor(a, dtype=torch.float32, device=self.device).contiguous()  # noqa: E731
        ids = [motion.body_names.index(b) for b in tracked_bodies]
        anchor = motion.body_names.index(anchor_body)
        self._data = {k: tensor(getattr(motion, k)) for k in ("joint_pos", "joint_vel")}
        self._data.update({k: tensor(getattr(motion, k)[:, ids]) for k in ARRAYS if k.startswith("body_")})
        self._data["anchor_pos_w"] = tensor(motion.body_pos_w[:, anchor])
        self._data["anchor_quat_w"] = tensor(motion.body_quat_w[:, anchor])
        # every per-frame array side by side [T, D]: ``lookup`` gathers a frame of all of them in one op
        self._packed = torch.cat([self._data[k].reshape(self.num_frames, -1) for k in ARRAYS], 1).contiguous()
        widths = [self._data[k][0].numel() for k in ARRAYS]
        starts = [sum(widths[:i]) for i in range(len(ARRAYS))]
        self._columns = {k: (slice(a, a + w), self._data[k].shape[1:]) for k, a, w in zip(ARRAYS, starts, widths)}
        self._anchor_tracked = tracked_bodies.index(anchor_body) if anchor_body in tracked_bodies else None
        self._ball_nominal = None if motion.ball_nominal is None else tensor(motion.ball_nominal)
        self._ball_radius, self._source = motion.ball_radius, motion.source
        self.strike_frame = motion.strike_frame  # the kick foot's peak-speed frame (-1: unknown)
        # adaptive sampling state (section 3.4): about one bin per second of motion
        self.num_bins = int(self.num_frames // round(1.0 / dt)) + 1
        self.bin_failed_count = torch.zeros(self.num_bins, device=self.device)
        self._current_bin_failed = torch.zeros(self.num_bins, device=self.device)
        k = torch.arange(cfg.adaptive_kernel_size, dtype=torch.float32, device=self.device)
        w = cfg.adaptive_lambda ** k
        self._kernel = (w / w.sum()).view(1, 1, -1)

    # --- lookup ---------------------------------------------------------------------------------------
    def joint_pos(self, frames: Tensor) -> Tensor:  # [N, 29]
        return self._data["joint_pos"].index_select(0, frames)

    def joint_vel(self, frames: Tensor) -> Tensor:  # [N, 29]
        return self._data["joint_vel"].index_select(0, frames)

    def body_pos_w(self, frames: Tensor) -> Tensor:  # [N, B, 3], tracked bodies
        return self._data["body_pos_w"].index_select(0, frames)

    def body_quat_w(self, frames: Tensor) -> Tensor:  # [N, B, 4] wxyz
        return self._data["body_quat_w"].index_select(0, frames)

    def body_lin_vel_w(self, frames: Tensor) -> Tensor:  # [N, B, 3]
        return self._data["body_lin_vel_w"].index_select(0, frames)

    def body_ang_vel_w(self, frames: Tensor) -> Tensor:  # [N, B, 3]
        return self._data["body_ang_vel_w"].index_select(0, frames)

    def lookup(self, frames: Tensor) -> dict[str, Tensor]:
        """Every array of ``format.ARRAYS`` at ``frames`` (the same values as their own lookups), as views of one
        gather."""
        rows = self._packed.index_select(0, frames)
        return {k: rows[:, sl].unflatten(1, shape) for k, (sl, shape) in self._columns.items()}

    def anchor_pos_w(self, frames: Tensor) -> Tensor:  # [N, 3]
        return self._data["anchor_pos_w"].index_select(0, frames)

    def anchor_quat_w(self, frames: Tensor) -> Tensor:  # [N, 4]
        return self._data["anchor_quat_w"].index_select(0, frames)

    # --- the ball the motion was made for ---------------------------------------------------------------
    @property
    def ball_nominal(self) -> Tensor:  # [3]
        """The nominal ball centre (m) in the motion's own frame, like ``body_pos_w`` (add the world's
        origin): resting on the floor (z = ``ball_radius``), its surface touching the kick foot's sole at
        ``strike_frame``, ahead of the foot along its direction of travel (``Motion.ball_nominal``)."""
        self._require_ball()
        return self._ball_nominal

    @property
    def ball_radius(self) -> float:
        """The radius (m) of the ball ``ball_nominal`` was derived for."""
        self._require_ball()
        return float(self._ball_radius)

    def _require_ball(self) -> None:
        if self._ball_nominal is None:
            raise MotionFormatError(f"motion {self._source!r} has no ball_nominal; derive it with "
                                    f"robonaldo.motion.checks.set_ball_nominal(motion, ball_radius) "
                                    f"(Motion.load does it for files that lack it)")

    # --- anchor-relative reference (section 3.3) ------------------------------------------------------
    def relative_body_poses(self, frames: Tensor, robot_anchor_pos_w: Tensor,
                            robot_anchor_quat_w: Tensor) -> tuple[Tensor, Tensor]:
        """The reference pose re-anchored on the robot anchor's xy and heading, keeping the reference height,
        roll and pitch: dp = (p_rob.x, p_rob.y, p_ref.z), dq = yaw(q_rob * q_ref^-1),
        p_i_rel = dp + R(dq)(p_i - p_ref), q_i_rel = dq * q_i. Returns ([N, B, 3], [N, B, 4])."""
        return _relative(self.anchor_pos_w(frames), self.anchor_quat_w(frames), self.body_pos_w(frames),
                         self.body_quat_w(frames), robot_anchor_pos_w, robot_anchor_quat_w)

    def relative_body_poses_of(self, frame: dict[str, Tensor], robot_anchor_pos_w: Tensor,
                               robot_anchor_quat_w: Tensor) -> tuple[Tensor, Tensor]:
        """``relative_body_poses`` of a ``lookup`` already made (its anchor is a tracked body's rows)."""
        if self._anchor_tracked is None:
            raise ValueError(f"the anchor {self.anchor_body!r} is not a tracked body; use relative_body_poses")
        pos, quat = frame["body_pos_w"], frame["body_quat_w"]
        a = self._anchor_tracked
        return _relative(pos[:, a], quat[:, a], pos, quat, robot_anchor_pos_w, robot_anchor_quat_w)

    # --- start frames (section 3.4) -------------------------------------------------------------------
    def sample_start(self, n: int, random=None) -> Tensor:
        """Start frames [n] for ``cfg.sampling``: adaptive, uniform (randint over [0, T)) or start (0).
        ``random``: the env's per-world streams, or a torch.Generator (``streams.as_stream``)."""
        t, random = self.num_frames, as_stream(random, self.device)
        if self.cfg.sampling == "start":
            return torch.zeros(n, dtype=torch.long, device=self.device)
        if self.cfg.sampling == "uniform":
            return random.randint(0, t, (n,))
        bins = self.sample_bins(n, random)
        u = random.rand((n,))
        return ((bins + u) / self.num_bins * (t - 1)).long()

    def sample_bins(self, n: int, random=None) -> Tensor:
        return as_stream(random, self.device).choice(self.sampling_probabilities(), n)

    def sampling_probabilities(self) -> Tensor:
        """p_b = failed_b + uniform_ratio / B, smoothed by the non-causal kernel w_k = lambda^k / sum
        (right-padded by replication), normalised."""
        version = (id(self.bin_failed_count), self.bin_failed_count._version)   # computed once per change
        if getattr(self, "_probabilities", (None, None))[0] == version:
            return self._probabilities[1]
        k = self.cfg.adaptive_kernel_size
        p = self.bin_failed_count + self.cfg.adaptive_uniform_ratio / self.num_bins
        p = F.pad(p.view(1, 1, -1), (0, k - 1), mode="replicate") if k > 1 else p.view(1, 1, -1)
        p = F.conv1d(p, self._kernel).view(-1)
        self._probabilities = (version, p / p.sum())
        return self._probabilities[1]

    def record_failures(self, frames: Tensor, failed: Optional[Tensor] = None) -> None:
        """Count terminated worlds (not time-outs) by the bin of their frame at failure (``failed``: a bool mask
        over ``frames``; None counts them all). BeyondMimic assigns once per step; this accumulates until
        ``update`` so several calls per step are safe. No host sync."""
        bins = torch.clamp(frames * self.num_bins // self.num_frames, 0, self.num_bins - 1)
        weights = None if failed is None else failed.to(self._current_bin_failed.dtype)
        self._current_bin_failed += torch.bincount(bins, weights=weights, minlength=self.num_bins).to(
            self._current_bin_failed)

    def update(self) -> None:
        """Once per env step: failed = alpha * current + (1 - alpha) * failed, then current = 0."""
        a = self.cfg.adaptive_alpha
        self.bin_failed_count.mul_(1.0 - a).add_(a * self._current_bin_failed)
        self._current_bin_failed.zero_()

    def metrics(self) -> dict[str, Tensor]:
        """Normalised entropy H / ln B, top-1 probability and top-1 bin / B of the sampling distribution, as 0-d
        tensors on the library's device (no host sync), computed once per change of the distribution. None under
        ``sampling`` uniform or start: the failure bins are then kept but sample nothing."""
        if self.cfg.sampling != "adaptive":
            return {}
        p = self.sampling_probabilities()
        if getattr(self, "_metrics", (None, None))[0] is not p:
            h = -(p * torch.log(p.clamp_min(1e-12))).sum()
            entropy = h / math.log(self.num_bins) if self.num_bins > 1 else torch.ones((), device=p.device)
            top1, bin_ = p.max(0)
            self._metrics = (p, {"sampling_entropy": entropy, "sampling_top1_prob": top1,
                                 "sampling_top1_bin": bin_.float() / self.num_bins})
        return self._metrics[1]

    # --- Stage 3 kick entry (paper appendix "Heuristic planner") --------------------------------------
    def sample_kick_entry(self, n: int, tau_kick: int, window: int, random=None) -> Tensor:
        """Frames uniform in [tau_kick - window, tau_kick + window], clamped to the clip."""
        if not 0 <= tau_kick < self.num_frames:
            raise ValueError(f"tau_kick={tau_kick} is outside the motion's frames [0, {self.num_frames - 1}] "
                             f"(the motion has no locomotion-to-kick boundary?)")
        offset = as_stream(random, self.device).randint(-window, window + 1, (n,))
        return torch.clamp(tau_kick + offset, 0, self.num_frames - 1)


def _relative(ref_pos: Tensor, ref_quat: Tensor, body_pos: Tensor, body_quat: Tensor, robot_anchor_pos_w: Tensor,
              robot_anchor_quat_w: Tensor) -> tuple[Tensor, Tensor]:
    """``MotionLibrary.relative_body_poses`` of the reference anchor (ref_pos [N, 3], ref_quat [N, 4]) and bodies."""
    dp = torch.cat([robot_anchor_pos_w[:, :2], ref_pos[:, 2:]], dim=-1)
    dq = yaw_quat(quat_mul(robot_anchor_quat_w, quat_conj(ref_quat))).unsqueeze(1)
    pos = dp.unsqueeze(1) + quat_apply_z(dq, body_pos - ref_pos.unsqueeze(1))
    return pos, quat_mul_z(dq, body_quat)
