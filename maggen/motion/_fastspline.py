"""Compiled kernels of :func:`maggen.motion.resample` (numba): uniform-grid not-a-knot cubic
splines, evaluated many columns at a time, and the quaternion conversions around them.

The reference path (scipy ``CubicSpline`` + numpy rotations) computes the same numbers;
``tests/motion`` checks that both agree to round-off."""
from __future__ import annotations

import numpy as np
from numba import njit

from .._rotkernels import scale_rotvecs


@njit(cache=True, nogil=True)
def rotvec_to_quat_continuous(v):
    """(T, J, 3) rotation vectors -> (T, J, 4) unit quaternions (w, x, y, z), signs chosen so that
    consecutive samples of a joint have a non-negative dot product."""
    T, J = v.shape[0], v.shape[1]
    q = np.empty((T, J, 4))
    for t in range(T):
        for j in range(J):
            x, y, z = v[t, j, 0], v[t, j, 1], v[t, j, 2]
            th = np.sqrt(x * x + y * y + z * z)
            if th < 1e-8:
                k = 0.5 - th * th / 48.0
            else:
                k = np.sin(0.5 * th) / th
            w, a, b, c = np.cos(0.5 * th), x * k, y * k, z * k
            if t > 0 and w * q[t - 1, j, 0] + a * q[t - 1, j, 1] + b * q[t - 1, j, 2] + c * q[t - 1, j, 3] < 0:
                w, a, b, c = -w, -a, -b, -c
            q[t, j, 0], q[t, j, 1], q[t, j, 2], q[t, j, 3] = w, a, b, c
    return q


@njit(cache=True, nogil=True)
def notaknot_second_derivatives(y, h):
    """Second derivatives (n, m) at the knots of the not-a-knot cubic spline through ``y`` (n, m)
    sampled every ``h``. Uniform spacing: the not-a-knot rows fix M1 and M[n-2] directly and the
    rest is one tridiagonal [1 4 1] system (Thomas algorithm). The right-hand side is formed on the
    fly and each row's loop over the m columns is branch-free, so it vectorises."""
    n, m = y.shape
    M = np.zeros((n, m))
    if n < 3:
        return M
    s = 6.0 / (h * h)
    if n == 3:
        for c in range(m):
            v = s * (y[2, c] - 2.0 * y[1, c] + y[0, c]) / 6.0
            M[0, c], M[1, c], M[2, c] = v, v, v
        return M
    for c in range(m):
        M[1, c] = s * (y[2, c] - 2.0 * y[1, c] + y[0, c]) / 6.0
        M[n - 2, c] = s * (y[n - 1, c] - 2.0 * y[n - 2, c] + y[n - 3, c]) / 6.0
    k = n - 4  # unknowns M[2] .. M[n-3]
    if k > 0:
        cp = np.empty(k)
        dp = np.empty((k, m))
        for r in range(k):
            i = r + 2
            denom = 4.0 - (cp[r - 1] if r > 0 else 0.0)
            cp[r] = 1.0 / denom
            first, last = r == 0, r == k - 1
            if first or last:
                for c in range(m):
                    rhs = s * (y[i + 1, c] - 2.0 * y[i, c] + y[i - 1, c])
                    if first:
                        rhs -= M[1, c]
                    if last:
                        rhs -= M[n - 2, c]
                    prev = dp[r - 1, c] if r > 0 else 0.0
                    dp[r, c] = (rhs - prev) / denom
            else:
                for c in range(m):
                    dp[r, c] = (s * (y[i + 1, c] - 2.0 * y[i, c] + y[i - 1, c]) - dp[r - 1, c]) / denom
        for c in range(m):
            M[k + 1, c] = dp[k - 1, c] - 0.0
        for r in range(k - 2, -1, -1):
            cr = cp[r]
            for c in range(m):
                M[r + 2, c] = dp[r, c] - cr * M[r + 3, c]
    for c in range(m):
        M[0, c] = 2.0 * M[1, c] - M[2, c]
        M[n - 1, c] = 2.0 * M[n - 2, c] - M[n - 3, c]
    return M


@njit(cache=True, nogil=True, inline="always")
def _segment(tk, h, n, hh):  # pragma: no cover - compiled
    """The knot interval i of time ``tk`` and the cubic's weights on y[i], y[i+1], M[i], M[i+1]
    (``hh`` = h²/6)."""
    x = tk / h
    i = min(max(int(np.floor(x)), 0), n - 2)
    b = x - i
    a = 1.0 - b
    return i, a, b, hh * (a * a * a - a), hh * (b * b * b - b)


@njit(cache=True, nogil=True)
def eval_spline(y, M, h, t):
    """Evaluate the spline (knots ``y``, second derivatives ``M``, spacing ``h``) at times ``t``
    (n_out,) measured from the first knot; returns (n_out, m)."""
    n, m = y.shape
    out = np.empty((t.shape[0], m))
    hh = h * h / 6.0
    for k in range(t.shape[0]):
        i, a, b, ca, cb = _segment(t[k], h, n, hh)
        for c in range(m):
            out[k, c] = a * y[i, c] + b * y[i + 1, c] + ca * M[i, c] + cb * M[i + 1, c]
    return out


@njit(cache=True, nogil=True, inline="always")
def _unit_matrix_into(w, x, y, z, M):  # pragma: no cover - compiled
    """Normalise the quaternion (w, x, y, z), write its rotation matrix into ``M`` (3, 3); return
    the unit quaternion with w >= 0 (the same rotation)."""
    nrm = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / nrm, x / nrm, y / nrm, z / nrm
    M[0, 0] = 1 - 2 * (y * y + z * z)
    M[0, 1] = 2 * (x * y - w * z)
    M[0, 2] = 2 * (x * z + w * y)
    M[1, 0] = 2 * (x * y + w * z)
    M[1, 1] = 1 - 2 * (x * x + z * z)
    M[1, 2] = 2 * (y * z - w * x)
    M[2, 0] = 2 * (x * z - w * y)
    M[2, 1] = 2 * (y * z + w * x)
    M[2, 2] = 1 - 2 * (x * x + y * y)
    if w < 0:
        return -w, -x, -y, -z
    return w, x, y, z


@njit(cache=True, nogil=True)
def quats_to_rot_and_rotvec(q):
    """(T, J, 4) non-normalised quaternions -> normalised rotation matrices (T, J, 3, 3) and
    rotation vectors (T, J, 3) (angle in [0, π])."""
    T, J = q.shape[0], q.shape[1]
    R = np.empty((T, J, 3, 3))
    v = np.empty((T, J, 3))
    for t in range(T):
        for j in range(J):
            w, x, y, z = _unit_matrix_into(q[t, j, 0], q[t, j, 1], q[t, j, 2], q[t, j, 3], R[t, j])
            s = np.sqrt(x * x + y * y + z * z)
            if s < 1e-8:
                f = 2.0 / w
            else:
                f = 2.0 * np.arctan2(s, w) / s
            v[t, j, 0], v[t, j, 1], v[t, j, 2] = x * f, y * f, z * f
    return R, v


def eval_rotation_spline(y, M, h, t):
    """:func:`eval_spline` of the quaternion components ``y`` (n, 4 J) and
    :func:`quats_to_rot_and_rotvec` of the result in one pass, without the (n_out, 4 J)
    intermediate: rotation matrices (n_out, J, 3, 3) and rotation vectors (n_out, J, 3).

    The rotation angles ``2 atan2(|xyz|, w)`` are taken by numpy's vectorised ``arctan2`` between two
    compiled passes (numba's is the scalar libm call, a quarter of the pass's time); they agree with
    the scalar path to a few 1e-16 rad (tests/motion)."""
    R, v, S, W = _eval_rotation_spline(y, M, h, t)
    scale_rotvecs(v, S, W, np.arctan2(S, W))
    return R, v


@njit(cache=True, nogil=True)
def _eval_rotation_spline(y, M, h, t):
    # Rotation matrices, and per joint the unit quaternion's vector part v (w >= 0), |v| and w.
    n = y.shape[0]
    J = y.shape[1] // 4
    R = np.empty((t.shape[0], J, 3, 3))
    v = np.empty((t.shape[0], J, 3))
    S = np.empty((t.shape[0], J))
    W = np.empty((t.shape[0], J))
    hh = h * h / 6.0
    for k in range(t.shape[0]):
        i, a, b, ca, cb = _segment(t[k], h, n, hh)
        for j in range(J):
            c = 4 * j
            w = a * y[i, c] + b * y[i + 1, c] + ca * M[i, c] + cb * M[i + 1, c]
            x = a * y[i, c + 1] + b * y[i + 1, c + 1] + ca * M[i, c + 1] + cb * M[i + 1, c + 1]
            yy = a * y[i, c + 2] + b * y[i + 1, c + 2] + ca * M[i, c + 2] + cb * M[i + 1, c + 2]
            z = a * y[i, c + 3] + b * y[i + 1, c + 3] + ca * M[i, c + 3] + cb * M[i + 1, c + 3]
            w, x, yy, z = _unit_matrix_into(w, x, yy, z, R[k, j])
            v[k, j, 0], v[k, j, 1], v[k, j, 2] = x, yy, z
            S[k, j] = np.sqrt(x * x + yy * yy + z * z)
            W[k, j] = w
    return R, v, S, W
