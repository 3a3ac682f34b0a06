"""Compiled scalar rotation helpers (numba), the formulas of :mod:`maggen.rotations` one rotation at
a time: for kernels that loop over frames and must not build (T, 24, 3, 3) temporaries.

Shared by the motion, body and dataset stages; they agree with the numpy versions to round-off
(``tests/motion``, ``tests/body``)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def exp_into(x, y, z, E):  # pragma: no cover - compiled
    """Rotation vector (x, y, z) rad -> rotation matrix written into ``E`` (3, 3): Rodrigues, with
    the Taylor terms of ``maggen.rotations.exp_so3`` below 1e-4 rad."""
    th2 = x * x + y * y + z * z
    th = np.sqrt(th2)
    if th < 1e-4:
        a = 1.0 - th2 / 6.0
        b = 0.5 - th2 / 24.0
    else:
        a = np.sin(th) / th
        b = (1.0 - np.cos(th)) / th2
    E[0, 0] = 1.0 - b * (y * y + z * z)
    E[1, 1] = 1.0 - b * (x * x + z * z)
    E[2, 2] = 1.0 - b * (x * x + y * y)
    E[0, 1] = b * x * y - a * z
    E[1, 0] = b * x * y + a * z
    E[0, 2] = b * x * z + a * y
    E[2, 0] = b * x * z - a * y
    E[1, 2] = b * y * z - a * x
    E[2, 1] = b * y * z + a * x


@njit(cache=True, nogil=True, inline="always")
def unit_quat_of(m):  # pragma: no cover - compiled
    """Rotation matrix ``m`` (3, 3) -> unit quaternion (w, x, y, z) with w >= 0, from the
    largest-diagonal branch (as ``maggen.rotations.matrix_to_quat``)."""
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    pick, best = 0, tr
    if m[0, 0] > best:
        pick, best = 1, m[0, 0]
    if m[1, 1] > best:
        pick, best = 2, m[1, 1]
    if m[2, 2] > best:
        pick = 3
    if pick == 0:
        w, x, y, z = 1 + tr, m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]
    elif pick == 1:
        w, x, y, z = m[2, 1] - m[1, 2], 1 + m[0, 0] - m[1, 1] - m[2, 2], m[0, 1] + m[1, 0], m[0, 2] + m[2, 0]
    elif pick == 2:
        w, x, y, z = m[0, 2] - m[2, 0], m[0, 1] + m[1, 0], 1 - m[0, 0] + m[1, 1] - m[2, 2], m[1, 2] + m[2, 1]
    else:
        w, x, y, z = m[1, 0] - m[0, 1], m[0, 2] + m[2, 0], m[1, 2] + m[2, 1], 1 - m[0, 0] - m[1, 1] + m[2, 2]
    nrm = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / nrm, x / nrm, y / nrm, z / nrm
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    return w, x, y, z


@njit(cache=True, nogil=True)
def rotvec_of(m):  # pragma: no cover - compiled
    """Rotation matrix ``m`` (3, 3) -> rotation vector (x, y, z) rad, angle in [0, π]:
    ``maggen.rotations.log_so3`` (quaternion from the largest-diagonal branch, w >= 0)."""
    w, x, y, z = unit_quat_of(m)
    s = np.sqrt(x * x + y * y + z * z)
    if s < 1e-8:
        k = 2.0 / (1.0 if w == 0 else w)
    else:
        k = 2.0 * np.arctan2(s, w) / s
    return x * k, y * k, z * k


@njit(cache=True, nogil=True)
def premultiply_rotvecs(M, v):  # pragma: no cover - compiled
    """Rotation vectors (T, 3) of ``M @ Exp(v[t])`` for a fixed rotation ``M`` (3, 3)."""
    out = np.empty_like(v)
    E = np.empty((3, 3))
    P = np.empty((3, 3))
    for t in range(v.shape[0]):
        exp_into(v[t, 0], v[t, 1], v[t, 2], E)
        for a in range(3):
            for b in range(3):
                P[a, b] = M[a, 0] * E[0, b] + M[a, 1] * E[1, b] + M[a, 2] * E[2, b]
        out[t, 0], out[t, 1], out[t, 2] = rotvec_of(P)
    return out


@njit(cache=True, nogil=True)
def _unit_quat_parts(R):  # pragma: no cover - compiled
    # Per rotation: the unit quaternion's vector part (w >= 0), its norm and w (log_so3's branch).
    T, J = R.shape[0], R.shape[1]
    v = np.empty((T, J, 3))
    S = np.empty((T, J))
    W = np.empty((T, J))
    for t in range(T):
        for j in range(J):
            w, x, y, z = unit_quat_of(R[t, j])
            v[t, j, 0], v[t, j, 1], v[t, j, 2] = x, y, z
            S[t, j] = np.sqrt(x * x + y * y + z * z)
            W[t, j] = w
    return v, S, W


@njit(cache=True, nogil=True)
def scale_rotvecs(v, S, W, A):  # pragma: no cover - compiled
    """In place: quaternion vector parts ``v`` (T, J, 3) (w >= 0, |v| = ``S``, w = ``W``) to
    rotation vectors, ``v *= 2 A / S`` with ``A = atan2(S, W)`` the half angle (``2 / w`` for the
    tiniest rotations), as ``maggen.rotations.quat_to_rotvec``."""
    for k in range(v.shape[0]):
        for j in range(v.shape[1]):
            sn = S[k, j]
            f = 2.0 / W[k, j] if sn < 1e-8 else 2.0 * A[k, j] / sn
            v[k, j, 0] *= f
            v[k, j, 1] *= f
            v[k, j, 2] *= f


def rotvecs_of(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (T, J, 3) of rotation matrices (T, J, 3, 3): ``maggen.rotations.log_so3``
    without its (T, J, 4, 4) candidate stack; the half angles by numpy's vectorised ``arctan2``
    between two compiled passes (equal to the numpy formula to a few 1e-16 rad)."""
    v, S, W = _unit_quat_parts(np.ascontiguousarray(R, dtype=np.float64))
    scale_rotvecs(v, S, W, np.arctan2(S, W))
    return v
