"""Physics backends behind one interface (``backend.PhysicsBackend``): the MuJoCo C engine batched over worlds
(``cpu``) and MuJoCo Warp (``mjwarp``). ``make_backend`` picks one by ``sim.backend``; the interface module imports
neither implementation.
"""

from robonaldo.sim.physics.backend import BackendUnavailable, PhysicsBackend, check_device, may_be_set

__all__ = ["BackendUnavailable", "PhysicsBackend", "check_device", "make_backend", "may_be_set"]


def make_backend(scene, sim_cfg, num_worlds: int, device: str = "cpu") -> PhysicsBackend:
    """Build the backend named by ``sim.backend`` (``warp`` runs on ``device``: cuda, or Warp's cpu device)."""
    if sim_cfg.backend == "cpu":
        if sim_cfg.warp is not None:
            raise ValueError("sim.warp configures sim.backend=warp; this config has sim.backend=cpu (use sim=warp)")
        from robonaldo.sim.physics.cpu import CpuRolloutBackend

        return CpuRolloutBackend(scene.model, num_worlds, sim_cfg.decimation, sim_cfg.nthread)
    if sim_cfg.backend == "warp":
        check_device(device)
        try:
            from robonaldo.sim.physics.mjwarp import WarpBackend
        except ImportError as e:
            raise BackendUnavailable(f"sim.backend=warp needs MuJoCo Warp ({e.name} is not installed): "
                                     "pip install -e '.[gpu]' (or sim.backend=cpu)") from None
        w = sim_cfg.warp
        return WarpBackend(scene.model, num_worlds, sim_cfg.decimation, device, nconmax=w.nconmax, njmax=w.njmax,
                           cuda_graph=w.cuda_graph, overflow_check_steps=w.overflow_check_steps)
    raise ValueError(f"sim.backend={sim_cfg.backend!r} is not available; valid backends: ['cpu', 'warp']")
