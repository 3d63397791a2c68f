"""CPU backend: the MuJoCo C engine batched over worlds with ``mujoco.rollout``'s persistent thread pool.

State lives in one float64 array ``[N, nstate]`` (mjSTATE_FULLPHYSICS); torch tensors are zero-copy views
of it. One ``rollout`` call per control step runs ``decimation`` substeps for all worlds with the GIL
released; there is no Python loop over worlds on the step path. Per-world models (for domain
randomization) are copies of the compiled model with no mesh data, made only when a field is varied.

Notes: ``rollout`` re-injects the full state and cold-starts the solver warmstart each call, and sensors
are those MuJoCo computes at the start of the last substep (one substep stale), as in mjlab.
"""

from __future__ import annotations

import copy
from typing import Sequence

import mujoco
import numpy as np
import torch
from mujoco import rollout

from robonaldo.core.threads import resolve as thread_count

_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


class CpuRolloutBackend:
    def __init__(self, model: mujoco.MjModel, num_worlds: int, decimation: int, nthread: int = 0):
        if num_worlds < 1:
            raise ValueError(f"num_worlds must be >= 1, got {num_worlds}")
        self.model = model
        self.num_worlds = num_worlds
        self.decimation = decimation
        self.device = torch.device("cpu")
        self.nq, self.nv, self.nu, self.nsensordata = model.nq, model.nv, model.nu, model.nsensordata
        self.nthread = thread_count(nthread)
        self.nstate = mujoco.mj_stateSize(model, _FULL)
        self._models: list[mujoco.MjModel] = [model] * num_worlds
        self._per_world = False
        self._datas = [mujoco.MjData(model) for _ in range(max(self.nthread, 1))]
        self._pool = rollout.Rollout(nthread=self.nthread)
        n, k = num_worlds, decimation
        self._state = np.zeros((n, self.nstate))
        self._ctrl = np.zeros((n, k, self.nu))
        self._out_state = np.zeros((n, k, self.nstate))
        self._out_sens = np.zeros((n, k, self.nsensordata))
        self._sens = np.zeros((n, self.nsensordata))
        d = self._datas[0]
        mujoco.mj_resetData(model, d)
        mujoco.mj_forward(model, d)
        mujoco.mj_getState(model, d, self._state[0], _FULL)
        self._state[:] = self._state[0]
        self._sens[:] = d.sensordata
        self._qpos_sl = slice(1, 1 + self.nq)
        self._qvel_sl = slice(1 + self.nq, 1 + self.nq + self.nv)
        self._t_state = torch.from_numpy(self._state)
        self._t_sens = torch.from_numpy(self._sens)
        self._t_sens_sub = torch.from_numpy(self._out_sens)

    # -- reads ---------------------------------------------------------------------------------------
    @property
    def qpos(self) -> torch.Tensor:
        return self._t_state[:, self._qpos_sl]

    @property
    def qvel(self) -> torch.Tensor:
        return self._t_state[:, self._qvel_sl]

    @property
    def sensordata(self) -> torch.Tensor:
        return self._t_sens

    @property
    def sensordata_substeps(self) -> torch.Tensor:
        """[N, decimation, nsensordata]: every substep of the last step (contacts last only a few)."""
        return self._t_sens_sub

    @property
    def time(self) -> torch.Tensor:
        return self._t_state[:, 0]

    # -- writes --------------------------------------------------------------------------------------
    def step(self, ctrl: torch.Tensor) -> None:
        self._ctrl[:] = ctrl.detach().to("cpu", torch.float64).numpy()[:, None, :]
        self._pool.rollout(self._models, self._datas, self._state, self._ctrl, control_spec=mujoco.mjtState.mjSTATE_CTRL,
                           skip_checks=True, nstep=self.decimation, state=self._out_state, sensordata=self._out_sens)
        self._state[:] = self._out_state[:, -1]
        self._sens[:] = self._out_sens[:, -1]

    def reset(self, world_ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None:
        ids = _ids(world_ids)
        if ids.size == 0:
            return
        self._state[ids, 0] = 0.0
        self._state[ids, self._qpos_sl] = qpos.detach().cpu().double().numpy()
        self._state[ids, self._qvel_sl] = qvel.detach().cpu().double().numpy()
        self._state[ids, 1 + self.nq + self.nv:] = 0.0
        self._forward(ids)

    def set_qvel(self, world_ids: torch.Tensor, qvel: torch.Tensor) -> None:
        ids = _ids(world_ids)
        self._state[ids, self._qvel_sl] = qvel.detach().cpu().double().numpy()

    def set_model_field(self, field: str, world_ids: torch.Tensor, values: torch.Tensor,
                        index: Sequence[int] | slice | None = None) -> None:
        if not hasattr(self.model, field):
            raise AttributeError(f"MjModel has no field {field!r}")
        if not self._per_world:
            self._models = [copy.copy(self.model) for _ in range(self.num_worlds)]
            self._per_world = True
        vals = values.detach().cpu().double().numpy()
        if isinstance(index, (list, tuple)):
            index = np.asarray(index)   # converted once, not once per world
        for i, w in enumerate(_ids(world_ids)):  # reset-time only, never on the step path
            arr = getattr(self._models[w], field)
            if index is None:
                arr[...] = vals[i]
            else:
                arr[index] = vals[i]

    def model_of(self, world: int) -> mujoco.MjModel:
        return self._models[world]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def _forward(self, ids: np.ndarray) -> None:
        """Sensors for freshly reset worlds: a zero-step forward pass with zero controls and a cold solver (reset-time
        only; the scratch data would otherwise carry another world's controls)."""
        d = self._datas[0]
        for w in ids:
            m = self._models[w]
            mujoco.mj_setState(m, d, self._state[w], _FULL)
            d.ctrl[:] = 0.0
            d.qacc_warmstart[:] = 0.0
            mujoco.mj_forward(m, d)
            self._sens[w] = d.sensordata
            self._out_sens[w] = d.sensordata


def _ids(world_ids) -> np.ndarray:
    if isinstance(world_ids, torch.Tensor):
        if world_ids.dtype == torch.bool:
            world_ids = world_ids.nonzero().flatten()
        return world_ids.cpu().numpy().astype(np.int64)
    return np.asarray(world_ids, dtype=np.int64)
