import numpy as np
import torch
from scipy.spatial.transform import Rotation

from robonaldo.core import rotations as rm


def _wxyz(r: Rotation) -> torch.Tensor:
    x, y, z, w = r.as_quat().T
    return torch.tensor(np.stack([w, x, y, z], -1), dtype=torch.float64)


def test_quaternion_helpers_against_scipy():
    rng = np.random.default_rng(0)
    a, b = Rotation.random(16, random_state=1), Rotation.random(16, random_state=2)
    qa, qb = _wxyz(a), _wxyz(b)
    v = torch.tensor(rng.normal(size=(16, 3)))
    assert torch.allclose(rm.quat_apply(qa, v), torch.tensor(a.apply(v.numpy())), atol=1e-12)
    assert torch.allclose(rm.quat_apply_inverse(qa, v), torch.tensor(a.inv().apply(v.numpy())), atol=1e-12)
    prod = rm.quat_mul(qa, qb)
    assert torch.allclose(rm.quat_apply(prod, v), torch.tensor((a * b).apply(v.numpy())), atol=1e-12)
    assert torch.allclose(rm.matrix_from_quat(qa), torch.tensor(a.as_matrix()), atol=1e-12)
    assert torch.allclose(rm.quat_error_angle(qa, qb), torch.tensor((a * b.inv()).magnitude()), atol=1e-9)
    rpy = rng.uniform(-1, 1, size=(16, 3))
    e = rm.quat_from_euler_xyz(*torch.tensor(rpy).T)
    ref = Rotation.from_euler("ZYX", rpy[:, ::-1])  # q_z(yaw) q_y(pitch) q_x(roll)
    assert torch.allclose(rm.quat_apply(e, v), torch.tensor(ref.apply(v.numpy())), atol=1e-12)
    yaw = rm.yaw_quat(qa)
    assert torch.allclose(yaw[:, 1:3], torch.zeros(16, 2, dtype=torch.float64), atol=1e-12)
    heading = lambda q: np.arctan2(*rm.quat_apply(q, torch.tensor([[1.0, 0, 0]] * 16, dtype=torch.float64))[:, [1, 0]].T)  # noqa: E731
    assert np.allclose(heading(yaw), heading(qa), atol=1e-9)
    r6 = rm.rot6d(qa)
    assert torch.allclose(r6, torch.tensor(a.as_matrix()[:, :, :2].reshape(16, 6)), atol=1e-12)


def test_the_z_rotation_product_is_the_general_product():
    a, b = Rotation.random(16, random_state=3), Rotation.random(16, random_state=4)
    zq = rm.yaw_quat(_wxyz(a))
    q = _wxyz(b).reshape(4, 4, 4)
    assert torch.allclose(rm.quat_mul_z(zq.reshape(4, 4, 4)[:, :1], q), rm.quat_mul(zq.reshape(4, 4, 4)[:, :1], q),
                          atol=1e-12)
    assert torch.allclose(rm.quat_mul_z(zq, _wxyz(b)), rm.quat_mul(zq, _wxyz(b)), atol=1e-12)


def test_the_z_rotation_apply_is_the_general_apply():
    zq = rm.yaw_quat(_wxyz(Rotation.random(16, random_state=5)))
    v = torch.tensor(np.random.default_rng(1).normal(size=(16, 3)))
    assert torch.allclose(rm.quat_apply_z(zq, v), rm.quat_apply(zq, v), atol=1e-12)
    assert torch.allclose(rm.quat_apply_z(zq[:4, None], v.reshape(4, 4, 3)),
                          rm.quat_apply(zq[:4, None].expand(4, 4, 4), v.reshape(4, 4, 3)), atol=1e-12)


def test_down_in_a_frame_is_the_rotated_down_vector():
    q = _wxyz(Rotation.random(16, random_state=6))
    down = torch.tensor([[0.0, 0.0, -1.0]] * 16, dtype=torch.float64)
    assert torch.allclose(rm.down_z_in_frame(q), rm.quat_apply_inverse(q, down)[:, 2], atol=1e-12)


def test_small_and_large_batches_give_the_same_products():
    """Up to rm._SMALL quaternions the product and rot6d use the bilinear tables; above, the explicit formulas."""
    big = rm._SMALL + 1
    a, b = _wxyz(Rotation.random(big, random_state=7)), _wxyz(Rotation.random(big, random_state=8))
    assert torch.allclose(rm.quat_mul(a[:16], b[:16]), rm.quat_mul(a, b)[:16], atol=1e-12)
    assert torch.allclose(rm.rot6d(a[:16]), rm.rot6d(a)[:16], atol=1e-12)
    assert torch.allclose(rm.rot6d(a), torch.tensor(Rotation.from_quat(a[:, [1, 2, 3, 0]].numpy()).as_matrix()[:, :, :2]
                                                    .reshape(big, 6)), atol=1e-12)
