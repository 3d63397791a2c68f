import mujoco
import numpy as np
import pytest
import torch

from robonaldo.sim.physics import make_backend
from robonaldo.sim.scene import reset_qpos


@pytest.fixture
def backend(cfg, scene):
    b = make_backend(scene, cfg.sim, 6)
    yield b
    b.close()


def _init(cfg, scene, n):
    q = torch.from_numpy(reset_qpos(scene, cfg.robot, cfg.scene)).repeat(n, 1)
    return q, torch.zeros(n, scene.model.nv, dtype=torch.float64)


def test_backend_matches_sequential_mj_step(cfg, scene, backend):
    n = backend.num_worlds
    q, qd = _init(cfg, scene, n)
    backend.reset(torch.arange(n), q, qd)
    ctrl = q[:, 7:36] + 0.1 * torch.randn(n, 29, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    for _ in range(10):
        backend.step(ctrl)
    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[:] = q[2].numpy()
    for i in range(10 * cfg.sim.decimation):
        if i % cfg.sim.decimation == 0:
            d.qacc_warmstart[:] = 0.0  # rollout starts each call cold
        d.ctrl[:] = ctrl[2].numpy()
        mujoco.mj_step(m, d)
    np.testing.assert_allclose(backend.qpos[2].numpy(), d.qpos, atol=1e-12)
    np.testing.assert_allclose(backend.qvel[2].numpy(), d.qvel, atol=1e-10)
    assert not torch.equal(backend.qpos[0], backend.qpos[2])  # worlds differ by their controls


def test_reset_touches_only_given_worlds_and_refreshes_sensors(cfg, scene, backend):
    n = backend.num_worlds
    q, qd = _init(cfg, scene, n)
    backend.reset(torch.arange(n), q, qd)
    for _ in range(3):
        backend.step(q[:, 7:36])
    before = backend.qpos.clone()
    q2 = q[:2].clone()
    q2[:, 0] += 1.0
    backend.reset(torch.tensor([1, 4]), q2, qd[:2])
    assert torch.equal(backend.qpos[0], before[0])
    assert backend.qpos[1, 0] == pytest.approx(1.0)
    pelvis = scene.blocks["body_pos"]
    assert backend.sensordata[1, pelvis.start] == pytest.approx(1.0)
    assert backend.sensordata[4, pelvis.start] == pytest.approx(1.0)


def test_per_world_model_variation_changes_only_that_world(cfg, scene, backend):
    n = backend.num_worlds
    q, qd = _init(cfg, scene, n)
    q[:, 0] = -3.0  # robot out of the way
    ball = scene.ball_qpos.start
    q[:, ball + 2] = 0.5
    backend.reset(torch.arange(n), q, qd)
    geom = scene.model.geom("ball_geom").id
    backend.set_model_field("geom_solref", torch.tensor([3]), torch.tensor([[0.02, 1.0]]), index=geom)
    for _ in range(20):
        backend.step(q[:, 7:36])
    z = backend.qpos[:, ball + 2].tolist()
    assert z[3] != pytest.approx(z[0], abs=1e-3)  # no bounce with MuJoCo's default solref
    assert z[0] == pytest.approx(z[5], abs=1e-12)


def test_unknown_backend_is_a_clear_error(cfg, scene):
    from dataclasses import replace

    with pytest.raises(ValueError, match=r"valid backends: \['cpu', 'warp'\]"):
        make_backend(scene, replace(cfg.sim, backend="physx"), 2)
