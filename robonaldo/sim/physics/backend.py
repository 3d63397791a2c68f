"""The physics backend interface: N worlds of one scene, stepped together.

The environment talks only to this interface, so the CPU engine (``mujoco.rollout``) and a GPU engine
(MuJoCo Warp) are interchangeable. All tensors are batched over worlds, shape ``[num_worlds, ...]``.
"""

from __future__ import annotations

from typing import Protocol, Sequence

import mujoco

import torch


class PhysicsBackend(Protocol):
    num_worlds: int
    device: torch.device
    nq: int
    nv: int
    nu: int
    nsensordata: int

    def step(self, ctrl: torch.Tensor) -> None:
        """Advance every world by ``decimation`` physics substeps holding ``ctrl`` [N, nu]."""

    def reset(self, world_ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None:
        """Set the state of worlds ``world_ids`` and recompute their sensors with zero controls (no time passes)."""

    @property
    def qpos(self) -> torch.Tensor:
        """[N, nq] joint positions (a live view: do not keep it across steps)."""

    @property
    def qvel(self) -> torch.Tensor:
        """[N, nv] joint velocities."""

    @property
    def sensordata(self) -> torch.Tensor:
        """[N, nsensordata] sensors at the last substep (or after the last reset)."""

    @property
    def sensordata_substeps(self) -> torch.Tensor:
        """[N, decimation, nsensordata] sensors of every substep of the last step."""

    @property
    def time(self) -> torch.Tensor:
        """[N] simulation time of each world."""

    def set_qvel(self, world_ids: torch.Tensor, qvel: torch.Tensor) -> None:
        """Overwrite velocities of some worlds (e.g. pushes) without moving them."""

    def set_model_field(self, field: str, world_ids: torch.Tensor, values: torch.Tensor,
                        index: Sequence[int] | slice | None = None) -> None:
        """Per-world model variation: ``model.<field>[index] = values[i]`` for each world in ``world_ids``."""

    def close(self) -> None:
        """Release threads and buffers."""


class BackendUnavailable(RuntimeError):
    """The configured backend or device cannot run here; the message says what to do (no traceback)."""


def may_be_set(mask: torch.Tensor) -> bool:
    """False only when ``mask`` is known to hold no True without a device sync: on the CPU a host read is free,
    so it is read; on a GPU the answer is always True (the work runs masked)."""
    return mask.device.type != "cpu" or bool(mask.any())


def check_device(device: str) -> None:
    """A ``cuda`` device needs a GPU that torch (and, for sim.backend=warp, Warp) can see."""
    if not str(device).startswith("cuda"):
        return
    if not torch.cuda.is_available():
        build = "a CPU-only build" if torch.version.cuda is None else f"built for CUDA {torch.version.cuda}"
        raise BackendUnavailable(f"device={device} but torch sees no CUDA GPU (torch {torch.__version__} is {build}). "
                                 "Nothing was run; use device=cpu, or run on a machine with an NVIDIA GPU and a CUDA "
                                 "build of torch (README: PyTorch)")


def scene_buffer_sizes(model: mujoco.MjModel) -> tuple[int, int]:
    """(nconmax, njmax) per world from the scene: every collidable geom on the floor at once (a fallen robot),
    with the most contacts its type pair can make, plus one contact of each robot geom with another geom (the
    ball, its own limbs); rows per contact from the pair's condim and the cone; plus joint limits and equalities."""
    plane = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE]
    colliding = [g for g in range(model.ngeom) if (model.geom_contype[g] or model.geom_conaffinity[g])
                 and g not in plane]
    per_pair = {mujoco.mjtGeom.mjGEOM_SPHERE: 1, mujoco.mjtGeom.mjGEOM_CAPSULE: 2,
                mujoco.mjtGeom.mjGEOM_ELLIPSOID: 1, mujoco.mjtGeom.mjGEOM_CYLINDER: 4}
    elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC

    def rows(condim: int) -> int:
        return condim if elliptic else (1 if condim == 1 else 2 * (condim - 1))

    ncon = njmax = 0
    for g in colliding:
        for p in plane:
            c = per_pair.get(int(model.geom_type[g]), 8)
            ncon += c
            njmax += c * rows(max(model.geom_condim[g], model.geom_condim[p]))
        ncon += 1
        njmax += rows(int(model.geom_condim.max()))
    njmax += int(model.jnt_limited.sum()) + 6 * model.neq
    return int(ncon), int(njmax)
