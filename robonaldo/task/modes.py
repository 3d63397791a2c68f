"""Stage-3 episode modes and the motion clock (paper Sec. "Stage 3: Task Generalization", appendix "Heuristic
planner").

Every episode starts in locomotion: the clock holds ``planner.loco_frame`` and the high-level controller's
command (``robonaldo.task.planner``) steers the anchor. When the controller triggers, the clock snaps to
``tau_kick`` (with training-time jitter in +-``window`` frames, drawn by failure-adaptive sampling over the
window) and the kick mode tracks the reference at full weight. At ball contact (or once the reference has passed
its strike by ``window`` frames without one) the post-kick stabilization mode holds the pose at the trigger as
the command for ``t_stab`` steps, then the clock resets to locomotion.

The reference is placed on the robot: while locomoting it follows the robot's anchor (xy and heading) every
step; at the trigger it is fixed so that the reference anchor at the entry frame sits on the robot's anchor.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import Tensor

from robonaldo.core.config import Removable
from robonaldo.task.planner import Command, make_controller
from robonaldo.core.rotations import quat_apply_z, quat_conj, quat_mul, quat_mul_z, yaw_quat
from robonaldo.core.streams import as_stream

if TYPE_CHECKING:
    from robonaldo.task.context import TaskContext

LOCO, KICK, STAB = 0, 1, 2
MODE_NAMES = ("locomotion", "kick", "stabilization")


def removed(cfg) -> set[Removable]:
    """What the method and the ablation remove of the Stage-3 interface (``Removable``), together."""
    return {Removable(r) for r in (*cfg.method.removes, *cfg.ablation.removes)}


def planner_active(cfg) -> bool:
    """Whether the config trains or evaluates through the Stage-3 interface (command, trigger, modes)."""
    p = cfg.stage.planner
    return p is not None and p.enabled and Removable.planner not in removed(cfg)


class FrameClock:
    """The reference clock of Stages 1 and 2 (the command term of a plain motion-tracking task): each world's
    frame starts where the events' ``start_frame`` sampler puts it, advances one per step and holds the clip's last
    frame; the reference stays where the motion is. ``KickModes`` is the same interface for Stage 3."""

    def __init__(self, num_frames: int):
        self.num_frames = num_frames

    def start_frames(self, env: "TaskContext", n: int) -> Tensor:
        return env.events.sampler["start_frame"](env, n)

    def reset(self, env: "TaskContext", ids: Tensor) -> None:
        pass

    def plan(self, env: "TaskContext") -> None:
        pass

    def place(self, pos: Tensor, quat: Tensor | None = None) -> tuple[Tensor, Tensor | None]:
        return pos, quat

    def rotate(self, vec: Tensor) -> Tensor:
        return vec

    def record_failures(self, failed: Tensor) -> None:
        pass

    def advance(self, env: "TaskContext") -> Tensor:
        return (env.frame + 1).clamp(max=self.num_frames - 1)

    def anchor_cue(self, env: "TaskContext") -> tuple[Tensor, Tensor]:
        """What the policy's anchor cue shows (world pose): the reference anchor."""
        return env.ref.anchor_pos_w, env.ref.anchor_quat_w

    def trigger_steps(self, ids: Tensor) -> Tensor:
        return torch.full_like(ids, -1)

    def episode_metrics(self, ids: Tensor) -> dict[str, Tensor]:
        return {}


class KickModes:
    """The reference clock of Stage 3 (``FrameClock``'s interface): locomotion, kick and stabilization modes."""

    def __init__(self, env: "TaskContext", jitter: bool):
        cfg, p = env.cfg, env.cfg.stage.planner
        removes = removed(cfg)   # the method's too: method.removes=[stabilization] is honoured, never ignored
        n, dev, lib = env.num_envs, env.device, env.motion
        strike = lib.strike_frame
        if not (0 <= p.loco_frame < p.tau_kick - p.window and p.tau_kick + p.window < lib.num_frames):
            raise ValueError(f"stage.planner: loco_frame={p.loco_frame}, tau_kick={p.tau_kick} +- {p.window} do not "
                             f"fit motion {cfg.motion.name!r} of {lib.num_frames} frames")
        if strike >= 0 and not p.tau_kick < strike:
            raise ValueError(f"stage.planner.tau_kick={p.tau_kick} is not before motion {cfg.motion.name!r}'s strike "
                             f"frame {strike}: the kick would start after the ball is struck")
        self.cfg, self.num_frames = p, lib.num_frames
        self.t_stab = 0 if Removable.stabilization in removes else p.t_stab
        self.adaptive = Removable.adaptive_sampling not in removes
        self.jitter = jitter   # the episodes' kick_entry_jitter: evaluation enters the kick at tau_kick exactly
        self.miss_frame = (strike if strike >= 0 else p.tau_kick) + p.window
        self.alpha, self.uniform_ratio = cfg.motion.adaptive_alpha, cfg.motion.adaptive_uniform_ratio
        self.controller = make_controller(cfg.controller, p, dev)

        self.mode = torch.full((n,), LOCO, dtype=torch.long, device=dev)
        self.entry = torch.zeros(n, dtype=torch.long, device=dev)          # entry offset + window, in [0, 2w]
        self.stab_left = torch.zeros(n, dtype=torch.long, device=dev)
        self.contacted_at_entry = torch.zeros(n, dtype=torch.bool, device=dev)
        self.trigger_step = torch.full((n,), -1, dtype=torch.long, device=dev)
        self.align_quat = torch.zeros(n, 4, device=dev)
        self.align_quat[:, 0] = 1.0
        self.align_off = torch.zeros(n, 3, device=dev)
        self.stab_pos = torch.zeros(n, 3, device=dev)
        self.stab_quat = self.align_quat.clone()
        self.entry_failed = torch.zeros(2 * p.window + 1, device=dev)
        self._entry_failed_now = torch.zeros_like(self.entry_failed)
        self.command = Command(torch.zeros(n, 3, device=dev), self.align_quat.clone(),
                               torch.zeros(n, dtype=torch.bool, device=dev))

    @property
    def kick_started(self) -> Tensor:
        """phi >= phi_kick: the kick (or its stabilization) is under way."""
        return self.mode != LOCO

    @property
    def locomoting(self) -> Tensor:
        return self.mode == LOCO

    # -- resets ----------------------------------------------------------------------------------------------------
    def start_frames(self, env: "TaskContext", n: int) -> Tensor:
        return torch.full((n,), self.cfg.loco_frame, dtype=torch.long, device=env.device)

    def anchor_cue(self, env: "TaskContext") -> tuple[Tensor, Tensor]:
        """The high-level command (paper Table "Policy observation vector", dagger)."""
        return self.command.pos_w, self.command.quat_w

    def trigger_steps(self, ids: Tensor) -> Tensor:
        return self.trigger_step[ids].clone()

    def episode_metrics(self, ids: Tensor) -> dict[str, Tensor]:
        return {"Metrics/kick_trigger_rate": (self.trigger_step[ids] >= 0).float().mean()}

    def reset(self, env: "TaskContext", ids: Tensor) -> None:
        self.mode[ids] = LOCO
        self.stab_left[ids] = 0
        self.trigger_step[ids] = -1
        self.controller.reset(env, ids)

    # -- the clock ---------------------------------------------------------------------------------------------------
    def advance(self, env: "TaskContext") -> Tensor:
        """The next frame of every world after a step, with the kick -> stabilization -> locomotion switches."""
        f = env.frame
        nxt = torch.where(self.mode == LOCO, torch.full_like(f, self.cfg.loco_frame),
                          (f + 1).clamp(max=self.num_frames - 1))
        contact = env.soccer.contacted & ~self.contacted_at_entry
        to_stab = (self.mode == KICK) & (contact | (f >= self.miss_frame))
        self.mode = torch.where(to_stab, STAB, self.mode)
        self.stab_left = torch.where(to_stab, self.t_stab, self.stab_left - (self.mode == STAB).long())
        back = (self.mode == STAB) & (self.stab_left <= 0)
        self.mode = torch.where(back, LOCO, self.mode)
        return torch.where(back, torch.full_like(f, self.cfg.loco_frame), nxt)

    def sample_entry(self, n: int, random, device, where: Tensor | None = None) -> Tensor:
        """Entry offsets in [0, 2w] (frame = tau_kick - w + offset): adaptive over the window (failures while
        kicking, plus uniform_ratio / B), uniform under ablation=no_adaptive_sampling, none at evaluation."""
        w = self.cfg.window
        if not self.jitter:
            return torch.full((n,), w, dtype=torch.long, device=device)
        if not self.adaptive:
            return as_stream(random, device).randint(0, 2 * w + 1, (n,), where)
        return as_stream(random, device).choice(self.entry_probabilities(), n, where)

    def entry_probabilities(self) -> Tensor:
        p = self.entry_failed + self.uniform_ratio / self.entry_failed.numel()
        return p / p.sum()

    def record_failures(self, failed: Tensor) -> None:
        """Terminations while kicking or stabilizing count against their entry offset (EMA as motion sampling)."""
        kicking = failed & (self.mode != LOCO)
        self._entry_failed_now += torch.bincount(self.entry, weights=kicking.float(),
                                                 minlength=self.entry_failed.numel())
        self.entry_failed.mul_(1.0 - self.alpha).add_(self.alpha * self._entry_failed_now)
        self._entry_failed_now.zero_()

    # -- the high-level command ---------------------------------------------------------------------------------
    def plan(self, env: "TaskContext") -> None:
        """Query the controller, apply its triggers (snap the clock, place the reference), and set the command the
        policy observes: the controller's, or the held stabilization pose."""
        cmd = self.controller.command(env)
        trig = cmd.trigger & (self.mode == LOCO)
        entry = self.sample_entry(env.num_envs, env.random, env.device, where=trig)
        env.frame = torch.where(trig, self.cfg.tau_kick - self.cfg.window + entry, env.frame)
        self.entry = torch.where(trig, entry, self.entry)
        self.mode = torch.where(trig, KICK, self.mode)
        self.contacted_at_entry = torch.where(trig, env.soccer.contacted, self.contacted_at_entry)
        self.trigger_step = torch.where(trig, env.episode_length_buf, self.trigger_step)

        robot_pos, robot_quat = env.robot.anchor_pos_w, env.robot.anchor_quat_w
        place = (self.mode == LOCO) | trig
        ref_pos, ref_quat = env.motion.anchor_pos_w(env.frame), env.motion.anchor_quat_w(env.frame)
        dq = yaw_quat(quat_mul(robot_quat, quat_conj(ref_quat)))
        off = robot_pos - quat_apply_z(dq, ref_pos)
        off = torch.cat([off[:, :2], torch.zeros_like(off[:, 2:])], -1)
        self.align_quat = torch.where(place[:, None], dq, self.align_quat)
        self.align_off = torch.where(place[:, None], off, self.align_off)
        self.stab_pos = torch.where(trig[:, None], torch.cat([robot_pos[:, :2], cmd.pos_w[:, 2:]], -1), self.stab_pos)
        self.stab_quat = torch.where(trig[:, None], yaw_quat(robot_quat), self.stab_quat)
        stab = (self.mode == STAB)[:, None]
        self.command = Command(torch.where(stab, self.stab_pos, cmd.pos_w), torch.where(stab, self.stab_quat, cmd.quat_w),
                               trig)

    def place(self, pos: Tensor, quat: Tensor | None = None) -> tuple[Tensor, Tensor | None]:
        """Reference positions [N, B, 3] (and orientations) moved onto the robot: p' = R p + o, q' = R q."""
        q = self.align_quat[:, None]
        p = quat_apply_z(q, pos) + self.align_off[:, None]
        return p, (None if quat is None else quat_mul_z(q, quat))

    def rotate(self, vec: Tensor) -> Tensor:
        return quat_apply_z(self.align_quat[:, None], vec)
