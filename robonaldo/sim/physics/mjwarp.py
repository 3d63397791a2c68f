"""MuJoCo Warp backend: N worlds of the scene in one ``mujoco_warp`` Data on a Warp device (CUDA, or Warp's CPU
device for tests).

State, controls and sensors are float32 Warp arrays; the properties are zero-copy torch views of them
(``wp.to_torch``) on the same device, so the environment never copies to the host. One control step is
``decimation`` calls of ``mjw.step``, each followed by a copy of its sensors into ``sensordata_substeps``; on
CUDA the whole step is one captured CUDA graph, elsewhere it runs eagerly. Resets are indexed torch writes into
the state plus a forward pass whose sensors are kept only where a per-world mask is set (a second graph), so
nothing is re-captured. Model fields varied per world (``set_model_field``) are expanded from one shared copy to
``[N, ...]`` on first use, before the graphs are (re)captured. Contact and constraint buffers are sized from the
scene (``backend.scene_buffer_sizes``); any overflow is counted per world and warned about (``overflows``).

Sensors have the CPU backend's timing: those of the last substep's forward pass, one substep stale.
"""

from __future__ import annotations

import warnings
from typing import Sequence

import mujoco
import mujoco_warp as mjw
import numpy as np
import torch
import warp as wp

from robonaldo.sim.physics.backend import BackendUnavailable, scene_buffer_sizes

# buffer overflows (results are wrong); solver iteration limits are not overflows (the C engine stops there too)
_BUFFER_OVERFLOWS = int(mjw.OverflowType.ALL & ~mjw.OverflowType.ITERATIONS & ~mjw.OverflowType.LS_ITERATIONS)


@wp.kernel
def _record_substep(sens: wp.array2d(dtype=float), out: wp.array3d(dtype=float), k: int):
    w, j = wp.tid()
    out[w, k, j] = sens[w, j]


@wp.kernel
def _keep_unmasked(mask: wp.array(dtype=int), saved: wp.array2d(dtype=float), sens: wp.array2d(dtype=float),
                   substeps: wp.array3d(dtype=float), nsub: int):
    """After a reset's forward pass: worlds not in ``mask`` get their sensors back; reset worlds' substeps all
    read the fresh sensors."""
    w, j = wp.tid()
    if mask[w] == 0:
        sens[w, j] = saved[w, j]
    else:
        for k in range(nsub):
            substeps[w, k, j] = sens[w, j]


@wp.kernel
def _count_overflows(overflow: wp.array(dtype=int), bits: int, counts: wp.array(dtype=int)):
    w = wp.tid()
    if overflow[w] & bits:
        counts[w] = counts[w] + 1
    overflow[w] = 0


class WarpBackend:
    def __init__(self, model: mujoco.MjModel, num_worlds: int, decimation: int, device: str = "cuda",
                 nconmax: int | None = None, njmax: int | None = None, cuda_graph: bool = True,
                 overflow_check_steps: int = 100):
        if num_worlds < 1:
            raise ValueError(f"num_worlds must be >= 1, got {num_worlds}")
        self.model, self.num_worlds, self.decimation = model, num_worlds, decimation
        self.nq, self.nv, self.nu, self.nsensordata = model.nq, model.nv, model.nu, model.nsensordata
        self.wp_device = wp.get_device(device)
        self.device = torch.device(wp.device_to_torch(self.wp_device))
        sized = scene_buffer_sizes(model)
        self.nconmax, self.njmax = nconmax or sized[0], njmax or sized[1]
        n, k = num_worlds, decimation
        with wp.ScopedDevice(self.wp_device):
            try:
                self.m = mjw.put_model(model)
            except NotImplementedError as e:
                raise BackendUnavailable(f"MuJoCo Warp does not support this scene: {e}. Nothing was run; use "
                                         "sim.backend=cpu, or remove that element from the scene") from None
            self.m.opt.warn_overflow = 0   # counted here and warned about once per check, not printed per kernel
            self.d = mjw.make_data(model, nworld=n, nconmax=self.nconmax, njmax=self.njmax)
            mjw.forward(self.m, self.d)   # the sensors of qpos0, as the CPU backend's
            self._substeps = wp.zeros((n, k, self.nsensordata), dtype=float)
            self._saved = wp.zeros((n, self.nsensordata), dtype=float)
            self._mask = wp.zeros(n, dtype=int)
            self._overflow_counts = wp.zeros(n, dtype=int)
        t = wp.to_torch
        self._t_qpos, self._t_qvel, self._t_time = t(self.d.qpos), t(self.d.qvel), t(self.d.time)
        self._t_ctrl, self._t_sens, self._t_sub = t(self.d.ctrl), t(self.d.sensordata), t(self._substeps)
        self._t_warm, self._t_act, self._t_mask = t(self.d.qacc_warmstart), t(self.d.act), t(self._mask)
        self._t_overflows = t(self._overflow_counts)
        self._t_sub[:] = self._t_sens[:, None]
        self.use_graph = cuda_graph and self.wp_device.is_cuda and wp.is_mempool_enabled(self.wp_device)
        self._graphs: dict[str, object] = {}
        self.overflow_check_steps = overflow_check_steps
        self._steps, self._warned = 0, 0
        self._per_world: set[str] = set()

    # -- reads ---------------------------------------------------------------------------------------
    @property
    def qpos(self) -> torch.Tensor:
        return self._t_qpos

    @property
    def qvel(self) -> torch.Tensor:
        return self._t_qvel

    @property
    def sensordata(self) -> torch.Tensor:
        return self._t_sens

    @property
    def sensordata_substeps(self) -> torch.Tensor:
        """[N, decimation, nsensordata]: every substep of the last step (contacts last only a few)."""
        return self._t_sub

    @property
    def time(self) -> torch.Tensor:
        return self._t_time

    @property
    def overflows(self) -> torch.Tensor:
        """[N] control steps of each world in which a contact or constraint buffer overflowed."""
        return self._t_overflows

    # -- writes --------------------------------------------------------------------------------------
    def step(self, ctrl: torch.Tensor) -> None:
        self._t_ctrl.copy_(ctrl.detach())
        self._run("step", self._step_kernels)
        self._steps += 1
        if self._steps % self.overflow_check_steps == 0:
            self.check_overflows()

    def physics_only(self, ctrl: torch.Tensor) -> None:
        """``decimation`` bare ``mjw.step`` calls holding ``ctrl`` (a graph on CUDA; no sensor copies or overflow
        counts): the bench's physics_only row."""
        self._t_ctrl.copy_(ctrl.detach())
        self._run("physics", lambda: [mjw.step(self.m, self.d) for _ in range(self.decimation)])

    def reset(self, world_ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None:
        ids = world_ids.to(self.device)
        if ids.dtype == torch.bool:
            ids = ids.nonzero().flatten()
        if ids.numel() == 0:
            return
        self._t_time[ids] = 0.0
        self._t_qpos[ids] = qpos.detach().to(self._t_qpos)
        self._t_qvel[ids] = qvel.detach().to(self._t_qvel)
        self._t_warm[ids] = 0.0
        self._t_ctrl[ids] = 0.0   # the reset's sensors are those of zero controls, as the CPU backend's
        if self._t_act.numel():
            self._t_act[ids] = 0.0
        self._t_mask.zero_()
        self._t_mask[ids] = 1
        self._run("forward", self._forward_kernels)

    def set_qvel(self, world_ids: torch.Tensor, qvel: torch.Tensor) -> None:
        self._t_qvel[world_ids.to(self.device)] = qvel.detach().to(self._t_qvel)

    def set_model_field(self, field: str, world_ids: torch.Tensor, values: torch.Tensor,
                        index: Sequence[int] | slice | None = None) -> None:
        if not hasattr(self.model, field):
            raise AttributeError(f"MjModel has no field {field!r}")
        if field not in self._per_world:
            self._expand(field)
        arr = wp.to_torch(getattr(self.m, field))
        ids = world_ids.to(self.device)
        vals = values.detach().to(arr)
        if index is None:
            arr[ids] = vals
        else:
            sel = torch.as_tensor(np.arange(arr.shape[1])[index], device=self.device).reshape(-1)
            arr[ids[:, None], sel] = vals.reshape(ids.numel(), sel.numel(), *arr.shape[2:])

    def model_field(self, field: str) -> torch.Tensor:
        """The Warp model's field as a torch view: ``[1 | N, ...]``."""
        return wp.to_torch(getattr(self.m, field))

    def check_overflows(self) -> int:
        """Warn when any world overflowed since the last warning (one host read); returns the total count."""
        total = int(self._t_overflows.sum())
        if total > self._warned:
            worlds = int((self._t_overflows > 0).sum())
            warnings.warn(f"MuJoCo Warp: contact/constraint buffers overflowed in {total - self._warned} world-steps "
                          f"({worlds} worlds so far; nconmax={self.nconmax}, njmax={self.njmax} per world): contacts "
                          "were dropped. Raise sim.warp.nconmax / sim.warp.njmax", RuntimeWarning, stacklevel=2)
            self._warned = total
        return total

    def close(self) -> None:
        if self._steps:
            self.check_overflows()
        self._graphs.clear()

    # -- internals -----------------------------------------------------------------------------------
    def _step_kernels(self) -> None:
        n, ns = self.num_worlds, self.nsensordata
        for k in range(self.decimation):
            mjw.step(self.m, self.d)
            wp.launch(_record_substep, dim=(n, ns), inputs=[self.d.sensordata, self._substeps, k])
        wp.launch(_count_overflows, dim=n, inputs=[self.d.overflow, _BUFFER_OVERFLOWS, self._overflow_counts])

    def _forward_kernels(self) -> None:
        n, ns = self.num_worlds, self.nsensordata
        wp.copy(self._saved, self.d.sensordata)
        mjw.forward(self.m, self.d)
        wp.launch(_keep_unmasked, dim=(n, ns), inputs=[self._mask, self._saved, self.d.sensordata, self._substeps,
                                                      self.decimation])

    def _run(self, name: str, kernels) -> None:
        with wp.ScopedDevice(self.wp_device):
            if not self.use_graph:
                kernels()
                return
            graph = self._graphs.get(name)
            if graph is None:  # captured on first use (as mjlab does: no eager warm-up, which would step twice)
                with wp.ScopedCapture() as capture:
                    kernels()
                graph = self._graphs[name] = capture.graph
            wp.capture_launch(graph)

    def _expand(self, field: str) -> None:
        """One shared copy of a model field -> one per world, before any graph is (re)captured."""
        spec = next((f.type for f in _model_fields() if f.name == field), None)
        if spec is None or getattr(spec, "shape", ("",))[0] != "*":
            batched = sorted(f.name for f in _model_fields() if getattr(f.type, "shape", ("",))[:1] == ("*",))
            raise BackendUnavailable(f"MuJoCo Warp cannot vary model field {field!r} per world (its per-world "
                                     f"fields: {', '.join(batched)}). Nothing was run; use sim.backend=cpu for this "
                                     "randomization, or drop it from dr")
        src = getattr(self.m, field)
        with wp.ScopedDevice(self.wp_device):
            tiled = wp.empty((self.num_worlds, *src.shape[1:]), dtype=src.dtype)
        wp.to_torch(tiled).copy_(wp.to_torch(src).expand(self.num_worlds, *wp.to_torch(src).shape[1:]))
        setattr(self.m, field, tiled)
        self._per_world.add(field)
        self._graphs.clear()


def _model_fields():
    import dataclasses

    return dataclasses.fields(mjw.Model)
