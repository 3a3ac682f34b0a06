"""Compiled label passes: one loop over frames per record part, no (T, 6, 3, 3) temporaries.

Each kernel computes exactly what the numpy definitions in :mod:`maggen.fusion.labels` compute —
the same float64 operations in the same order (sums in index order, as numpy's matmul and einsum
do them for 3-term sums; ``wrap_angle`` as numpy's ``mod``), rounded to float32 once at the store.
The tests compare both on generated sequences.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@njit(cache=True, nogil=True, inline="always")
def _wrap(a):
    """:func:`maggen.rotations.wrap_angle` of one float64: numpy's ``mod(a + π, 2π) − π``, −π -> π."""
    m = a + _PI
    if not 0.0 <= m < _TWO_PI:          # fmod is the identity on [0, 2π): skip it there
        m = np.fmod(m, _TWO_PI)         # exact, like C fmod
    if m != 0.0:
        if m < 0.0:
            m += _TWO_PI
    else:
        m = 0.0
    w = m - _PI
    return _PI if w == -_PI else w


@njit(cache=True, nogil=True)
def variant_into(R, rot, has_rot, R_gt, acc, gyr, g, R32, accG32, gyrG32, th32, de32):
    """The per-variant record of T frames of six IMUs, written into float32 outputs.

    R (T, 6, 3, 3) estimates (filter frame if ``has_rot``, then turned to ``rot @ R``, rot (3, 3));
    R_gt (T, 6, 3, 3); acc, gyr (T, 6, 3) sensor frame; g (3,) world gravity, m/s².
    Outputs: R32 (T, 6, 3, 3) world estimates; accG32 = R a + g, gyrG32 = R ω (T, 6, 3);
    th32 (T, 6) yaw errors θ = yaw(R R_gtᵀ); de32 (T, 5) Δ = wrap(θ_leaf − θ_root).
    """
    T = R.shape[0]
    th = np.empty(6)
    # rows of rot as scalars (registers, not a scratch array the compiler must keep in memory)
    q00, q01, q02 = rot[0, 0], rot[0, 1], rot[0, 2]
    q10, q11, q12 = rot[1, 0], rot[1, 1], rot[1, 2]
    q20, q21, q22 = rot[2, 0], rot[2, 1], rot[2, 2]
    g0, g1, g2 = g[0], g[1], g[2]
    for t in range(T):
        for s in range(6):
            X = R[t, s]
            if has_rot:     # W = rot @ X, each entry a 3-term sum in index order (numpy's matmul)
                w00 = q00 * X[0, 0] + q01 * X[1, 0] + q02 * X[2, 0]
                w01 = q00 * X[0, 1] + q01 * X[1, 1] + q02 * X[2, 1]
                w02 = q00 * X[0, 2] + q01 * X[1, 2] + q02 * X[2, 2]
                w10 = q10 * X[0, 0] + q11 * X[1, 0] + q12 * X[2, 0]
                w11 = q10 * X[0, 1] + q11 * X[1, 1] + q12 * X[2, 1]
                w12 = q10 * X[0, 2] + q11 * X[1, 2] + q12 * X[2, 2]
                w20 = q20 * X[0, 0] + q21 * X[1, 0] + q22 * X[2, 0]
                w21 = q20 * X[0, 1] + q21 * X[1, 1] + q22 * X[2, 1]
                w22 = q20 * X[0, 2] + q21 * X[1, 2] + q22 * X[2, 2]
            else:
                w00, w01, w02 = X[0, 0], X[0, 1], X[0, 2]
                w10, w11, w12 = X[1, 0], X[1, 1], X[1, 2]
                w20, w21, w22 = X[2, 0], X[2, 1], X[2, 2]
            O = R32[t, s]
            O[0, 0], O[0, 1], O[0, 2] = w00, w01, w02
            O[1, 0], O[1, 1], O[1, 2] = w10, w11, w12
            O[2, 0], O[2, 1], O[2, 2] = w20, w21, w22
            a0, a1, a2 = np.float64(acc[t, s, 0]), np.float64(acc[t, s, 1]), np.float64(acc[t, s, 2])
            accG32[t, s, 0] = (w00 * a0 + w01 * a1 + w02 * a2) + g0
            accG32[t, s, 1] = (w10 * a0 + w11 * a1 + w12 * a2) + g1
            accG32[t, s, 2] = (w20 * a0 + w21 * a1 + w22 * a2) + g2
            a0, a1, a2 = np.float64(gyr[t, s, 0]), np.float64(gyr[t, s, 1]), np.float64(gyr[t, s, 2])
            gyrG32[t, s, 0] = w00 * a0 + w01 * a1 + w02 * a2
            gyrG32[t, s, 1] = w10 * a0 + w11 * a1 + w12 * a2
            gyrG32[t, s, 2] = w20 * a0 + w21 * a1 + w22 * a2
            # yaw_of(W R_gtᵀ) about +Y: atan2(M02 − M20, trace(M) − M11), M_ab = Σ_l W_al R_gt,bl
            G = R_gt[t, s]
            m00 = w00 * G[0, 0] + w01 * G[0, 1] + w02 * G[0, 2]
            m11 = w10 * G[1, 0] + w11 * G[1, 1] + w12 * G[1, 2]
            m22 = w20 * G[2, 0] + w21 * G[2, 1] + w22 * G[2, 2]
            m02 = w00 * G[2, 0] + w01 * G[2, 1] + w02 * G[2, 2]
            m20 = w20 * G[0, 0] + w21 * G[0, 1] + w22 * G[0, 2]
            y = math.atan2(m02 - m20, ((m00 + m11) + m22) - m11)
            if y == -_PI:
                y = _PI
            th[s] = y
            th32[t, s] = y
        for k in range(5):
            de32[t, k] = _wrap(th[k] - th[5])


@njit(cache=True, nogil=True)
def truth_into(B, F, h_earth, min_h, B32, dev32, head32):
    """B (T, 6, 3) µT world -> B32, ``|B| / F − 1`` and ``wrap(heading(B) − h_earth)`` (T, 6) float32.

    heading(B) = wrap(atan2(−B_z, B_x)), NaN where ``hypot(B_x, B_z) < min_h``.
    """
    T, n = B.shape[0], B.shape[1]
    for t in range(T):
        for s in range(n):
            x, y, z = B[t, s, 0], B[t, s, 1], B[t, s, 2]
            B32[t, s, 0] = x
            B32[t, s, 1] = y
            B32[t, s, 2] = z
            dev32[t, s] = math.sqrt((x * x + y * y) + z * z) / F - 1.0
            # hypot only near the bound (it is slow); x² + z² > 4 min_h² implies hypot > min_h
            if x * x + z * z <= 4.0 * min_h * min_h and math.hypot(x, z) < min_h:
                head32[t, s] = np.nan
            else:
                head32[t, s] = _wrap(_wrap(math.atan2(-z, x)) - h_earth)
