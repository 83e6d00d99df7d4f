"""Unit-quaternion helpers for root orientations. Scalar-first (w, x, y, z) unless a name says otherwise."""

from __future__ import annotations

import numpy as np

NORM_TOLERANCE = 1e-3
"""Largest ``| |q| - 1 |`` a stored root quaternion may have."""


def xyzw_to_wxyz(q: np.ndarray) -> np.ndarray:
    """(..., 4) scalar-last to scalar-first."""
    return q[..., [3, 0, 1, 2]]


def wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """(..., 4) scalar-first to scalar-last."""
    return q[..., [1, 2, 3, 0]]


def normalize_continuous(q: np.ndarray) -> np.ndarray:
    """Unit-normalise a (T, 4) quaternion track and flip signs so neighbours lie in the same hemisphere.

    q and -q are the same rotation; trackers and finite differences need the track not to jump between them.

    Raises:
        ValueError: when a quaternion has (near) zero norm and so names no rotation; the message gives the frame.
    """
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    bad = np.flatnonzero(norm[:, 0] < 1e-6)
    if bad.size:
        raise ValueError(f"root quaternion has zero norm at frame {int(bad[0])}")
    # Leave quaternions that are unit to float32 precision as they are, so a stored track re-imports bit-identical.
    unit = q / np.where(np.abs(norm - 1.0) < 1e-6, 1.0, norm)
    flips = np.einsum("ij,ij->i", unit[1:], unit[:-1]) < 0
    sign = np.concatenate([[1.0], np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)])
    return unit * sign[:, None].astype(unit.dtype)


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 4) Hamilton products ``a ⊗ b``."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def conjugate(q: np.ndarray) -> np.ndarray:
    """(..., 4) inverse rotations of unit quaternions."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def yaw(q: np.ndarray) -> np.ndarray:
    """(...,) heading angle, rad: the rotation about the world z-axis of the body's x-axis."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(..., 3) vectors ``v`` rotated by the unit quaternions ``q`` (..., 4), broadcast against each other."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def rotation_vector(q: np.ndarray) -> np.ndarray:
    """(..., 3) axis times angle (rad, in [0, π]) of the unit quaternions (..., 4): the logarithm map, ``2·log q``."""
    q = np.where(q[..., :1] < 0, -q, q)  # the shorter way round
    sine = np.linalg.norm(q[..., 1:], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(sine, q[..., :1])
    # angle / sin(angle/2) tends to 2 as the angle vanishes.
    scale = np.where(sine > 1e-12, angle / np.maximum(sine, 1e-12), 2.0)
    return q[..., 1:] * scale


def slerp(a: np.ndarray, b: np.ndarray, share: np.ndarray) -> np.ndarray:
    """(..., 4) spherical linear interpolation from unit quaternions ``a`` to ``b`` (..., 4) by ``share`` (...,) in
    [0, 1], along the shorter arc; unit norm. Nearly equal pairs are interpolated linearly and normalised, which is
    exact to float64 precision there and avoids dividing by a vanishing sine."""
    share = np.asarray(share, dtype=np.float64)[..., None]
    dot = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(dot < 0, -b, b)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sine = np.sin(theta)
    near = sine < 1e-6
    safe = np.where(near, 1.0, sine)
    wa = np.where(near, 1.0 - share, np.sin((1.0 - share) * theta) / safe)
    wb = np.where(near, share, np.sin(share * theta) / safe)
    out = wa * a + wb * b
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices of unit quaternions (..., 4) w,x,y,z."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


def from_rotation_vector(v: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions of the axis-times-angle vectors (..., 3) (rad): the exponential map, inverse of
    :func:`rotation_vector`."""
    v = np.asarray(v, dtype=np.float64)
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    # sin(angle/2) / angle tends to 1/2 as the angle vanishes.
    scale = np.where(angle > 1e-12, np.sin(angle / 2) / np.maximum(angle, 1e-12), 0.5)
    return np.concatenate([np.cos(angle / 2), v * scale], axis=-1)


_AXES = {"x": 1, "y": 2, "z": 3}


def from_euler(angles: np.ndarray, axes: str) -> np.ndarray:
    """(..., 4) unit quaternions of Euler angles (..., 3) (rad) about the intrinsic ``axes`` in order, e.g. ``"zyx"``:
    ``q = q_a0 ⊗ q_a1 ⊗ q_a2``, i.e. the matrix ``R_a0 · R_a1 · R_a2`` (BVH's convention for its CHANNELS order)."""
    angles = np.asarray(angles, dtype=np.float64)
    out = None
    for k, axis in enumerate(axes.lower()):
        q = np.zeros((*angles.shape[:-1], 4))
        q[..., 0] = np.cos(angles[..., k] / 2)
        q[..., _AXES[axis]] = np.sin(angles[..., k] / 2)
        out = q if out is None else multiply(out, q)
    return out


def from_matrix(m: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions w,x,y,z (w ≥ 0) of rotation matrices (..., 3, 3).

    Each quaternion is read from the largest of its four squared components (4w², 4x², 4y², 4z² are all sums of
    the diagonal), so no division is by a small number whatever the rotation."""
    m = np.asarray(m, dtype=np.float64)
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    candidates = np.stack([
        np.stack([1 + m00 + m11 + m22, m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                  m[..., 1, 0] - m[..., 0, 1]], axis=-1),
        np.stack([m[..., 2, 1] - m[..., 1, 2], 1 + m00 - m11 - m22, m[..., 0, 1] + m[..., 1, 0],
                  m[..., 0, 2] + m[..., 2, 0]], axis=-1),
        np.stack([m[..., 0, 2] - m[..., 2, 0], m[..., 0, 1] + m[..., 1, 0], 1 - m00 + m11 - m22,
                  m[..., 1, 2] + m[..., 2, 1]], axis=-1),
        np.stack([m[..., 1, 0] - m[..., 0, 1], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1],
                  1 - m00 - m11 + m22], axis=-1),
    ], axis=-2)  # row k is the quaternion times 4·(its component k)
    best = np.argmax(np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22,
                               1 - m00 - m11 + m22], axis=-1), axis=-1)
    q = np.take_along_axis(candidates, best[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 4) the smallest rotations turning the directions ``a`` into ``b`` (..., 3, any non-zero length). For
    opposite directions, where every axis at right angles is as small, it turns about the one that is also at right
    angles to the coordinate axis least aligned with ``a``."""
    a = np.asarray(a, dtype=np.float64) / np.linalg.norm(a, axis=-1, keepdims=True)
    b = np.asarray(b, dtype=np.float64) / np.linalg.norm(b, axis=-1, keepdims=True)
    q = np.concatenate([1.0 + np.sum(a * b, axis=-1, keepdims=True), np.cross(a, b)], axis=-1)
    least = np.eye(3)[np.argmin(np.abs(a), axis=-1)]
    opposite = np.concatenate([np.zeros((*a.shape[:-1], 1)), np.cross(a, least)], axis=-1)
    q = np.where(q[..., :1] < 1e-9, opposite, q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)
