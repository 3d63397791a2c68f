"""Batched torch quaternion helpers (wxyz, Hamilton convention), shared by the motion library and the
environment. Every function broadcasts over leading axes."""

from __future__ import annotations

import torch
from torch import Tensor


# Small batches (up to _SMALL quaternions) are dominated by per-op overhead, not arithmetic: there the product
# (bilinear in the components) and rot6d (quadratic, plus a constant) are one outer product and one matmul with a
# constant table (3-4 tensor ops instead of ~30). The tables are derived once from the explicit formulas, which
# larger batches use (cheaper per element), so the two paths cannot disagree.
_SMALL = 2048
_TABLES: dict = {}


def _small(*xs: Tensor) -> bool:
    return max(x.shape[:-1].numel() for x in xs) <= _SMALL


def _outer(a: Tensor, b: Tensor) -> Tensor:
    return (a.unsqueeze(-1) * b.unsqueeze(-2)).flatten(-2)


def _bilinear_table(f, like: Tensor) -> Tensor:
    """T [16, width] with f(a, b) = outer(a, b) @ T, for f bilinear in two quaternions."""
    key = (f, like.dtype, like.device)
    if key not in _TABLES:
        e = torch.eye(4, dtype=like.dtype)
        _TABLES[key] = torch.stack([f(e[j], e[k]) for j in range(4) for k in range(4)]).to(like.device)
    return _TABLES[key]


def _quadratic_table(f, like: Tensor) -> tuple[Tensor, Tensor]:
    """(T [16, width], c [width]) with f(q) = outer(q, q) @ T + c, for f quadratic in one quaternion."""
    key = (f, like.dtype, like.device)
    if key not in _TABLES:
        e, zero = torch.eye(4, dtype=like.dtype), torch.zeros(4, dtype=like.dtype)
        c = f(zero)
        t = [(f(e[j]) - c) if j == k else (f(e[j] + e[k]) - f(e[j]) - f(e[k]) + c) / 2
             for j in range(4) for k in range(4)]
        _TABLES[key] = (torch.stack(t).to(like.device), c.to(like.device))
    return _TABLES[key]


def _explicit_mul(a: Tensor, b: Tensor) -> Tensor:
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                        aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], dim=-1)


def quat_mul(a: Tensor, b: Tensor) -> Tensor:
    """Hamilton product a * b."""
    if _small(a, b):
        return _outer(a, b) @ _bilinear_table(_explicit_mul, a)
    return _explicit_mul(a, b)


def quat_mul_z(zq: Tensor, q: Tensor) -> Tensor:
    """zq * q for a rotation about z only, zq = (c, 0, 0, s) (``yaw_quat``'s): (c w - s z, c x - s y, c y + s x,
    c z + s w), five tensor ops instead of the general product's thirty."""
    turned = q.flip(-1) * q.new_tensor([-1.0, -1.0, 1.0, 1.0])
    return zq[..., :1] * q + zq[..., 3:] * turned


def quat_apply_z(zq: Tensor, v: Tensor) -> Tensor:
    """Rotate v [..., 3] by a rotation about z only, zq = (c, 0, 0, s): the xy-plane rotation by the angle with
    cosine c^2 - s^2 and sine 2cs (``quat_apply`` without its two cross products)."""
    c, s = zq[..., :1], zq[..., 3:]
    cos, sin = c * c - s * s, 2.0 * c * s
    xy = v[..., :2]
    turned = xy.flip(-1) * xy.new_tensor([-1.0, 1.0])
    return torch.cat([cos * xy + sin * turned, v[..., 2:]], dim=-1)


def quat_conj(q: Tensor) -> Tensor:
    """Conjugate (the inverse of a unit quaternion)."""
    return torch.cat([q[..., :1], -q[..., 1:]], dim=-1)


def quat_apply(q: Tensor, v: Tensor) -> Tensor:
    """Rotate vectors v [..., 3] by unit quaternions q [..., 4]: v + 2w(u x v) + 2u x (u x v)."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * torch.linalg.cross(u, v, dim=-1)
    return v + w * t + torch.linalg.cross(u, t, dim=-1)


def yaw_from_quat(q: Tensor) -> Tensor:
    """Heading angle atan2(2(wz + xy), 1 - 2(y^2 + z^2)) (beyondmimic-in-mjlab section 3.3)."""
    w, x, y, z = q.unbind(-1)
    return torch.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quat_from_axis_angle(axis: Tensor, angle: Tensor) -> Tensor:
    """Unit quaternion of a rotation by ``angle`` [...] about unit ``axis`` [..., 3]."""
    half = 0.5 * angle.unsqueeze(-1)
    return torch.cat([torch.cos(half), axis * torch.sin(half)], dim=-1)


def quat_from_yaw(yaw: Tensor) -> Tensor:
    """Rotation by ``yaw`` [...] about world z."""
    z = torch.zeros(yaw.shape + (3,), dtype=yaw.dtype, device=yaw.device)
    z[..., 2] = 1.0
    return quat_from_axis_angle(z, yaw)


def yaw_quat(q: Tensor) -> Tensor:
    """The heading-only (z-rotation) part of q."""
    return quat_from_yaw(yaw_from_quat(q))


def quat_apply_inverse(q: Tensor, v: Tensor) -> Tensor:
    """Rotate vectors v by q^-1 (world -> frame of q): ``quat_apply`` with (w, -u), so t changes sign."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * torch.linalg.cross(u, v, dim=-1)
    return v - w * t + torch.linalg.cross(u, t, dim=-1)


def down_z_in_frame(q: Tensor) -> Tensor:
    """The z component of world down (0, 0, -1) in the frame of unit q: -R(q)_22 = 2(x^2 + y^2) - 1, i.e.
    ``quat_apply_inverse(q, down)[..., 2]`` in three tensor ops."""
    return 2.0 * q[..., 1:3].square().sum(-1) - 1.0


def quat_from_euler_xyz(roll: Tensor, pitch: Tensor, yaw: Tensor) -> Tensor:
    """q_z(yaw) * q_y(pitch) * q_x(roll) (beyondmimic-in-mjlab section 3.5)."""
    cr, sr = torch.cos(roll / 2), torch.sin(roll / 2)
    cp, sp = torch.cos(pitch / 2), torch.sin(pitch / 2)
    cy, sy = torch.cos(yaw / 2), torch.sin(yaw / 2)
    return torch.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                        cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], dim=-1)


def quat_error_angle(a: Tensor, b: Tensor) -> Tensor:
    """Angle in [0, pi] of the rotation between a and b: 2 atan2(|vec(a^-1 b)|, |w(a^-1 b)|), with
    w(a^-1 b) = a . b and vec(a^-1 b) = a_w b_v - b_w a_v - a_v x b_v."""
    w = (a * b).sum(-1)
    av, bv = a[..., 1:], b[..., 1:]
    vec = a[..., :1] * bv - b[..., :1] * av - torch.linalg.cross(av, bv, dim=-1)
    return 2.0 * torch.atan2(vec.norm(dim=-1), w.abs())


def _rotation_entries(q: Tensor, columns: tuple[int, ...]) -> Tensor:
    """R(q)'s entries of ``columns``, row-major, stacked on the last axis (only those are computed)."""
    w, x, y, z = q.unbind(-1)
    entry = {(0, 0): lambda: 1 - 2 * (y * y + z * z), (0, 1): lambda: 2 * (x * y - w * z),
             (0, 2): lambda: 2 * (x * z + w * y), (1, 0): lambda: 2 * (x * y + w * z),
             (1, 1): lambda: 1 - 2 * (x * x + z * z), (1, 2): lambda: 2 * (y * z - w * x),
             (2, 0): lambda: 2 * (x * z - w * y), (2, 1): lambda: 2 * (y * z + w * x),
             (2, 2): lambda: 1 - 2 * (x * x + y * y)}
    return torch.stack([entry[r, c]() for r in range(3) for c in columns], dim=-1)


def matrix_from_quat(q: Tensor) -> Tensor:
    """Rotation matrices [..., 3, 3] of unit quaternions."""
    return _rotation_entries(q, (0, 1, 2)).unflatten(-1, (3, 3))


def _explicit_rot6d(q: Tensor) -> Tensor:
    return _rotation_entries(q, (0, 1))


def rot6d(q: Tensor) -> Tensor:
    """First two columns of R(q), flattened row-major [R00, R01, R10, R11, R20, R21] (beyondmimic-in-mjlab
    section 4, motion_anchor_ori_b)."""
    if _small(q):
        table, const = _quadratic_table(_explicit_rot6d, q)
        return _outer(q, q) @ table + const
    return _explicit_rot6d(q)
