"""Rotations about the coordinate axes, built from one cosine and one sine per angle.

The generators compose thousands of elementary rotations (pitch about +X, yaw about +Y, roll about
+Z); :func:`maggen.rotations.axis_angle_matrix` would build each through the general Rodrigues
formula and a stack of skew matrices. The matrices are the same to round-off (a few 1e-16).
"""
from __future__ import annotations

import numpy as np

from ..rotations import axis_angle_matrix

# (axis index, the other two in right-handed order): R[i, i] = R[j, j] = c, R[j, i] = s, R[i, j] = -s
_PLANE = {0: (1, 2), 1: (2, 0), 2: (0, 1)}


def rot_axis(k: int, angle) -> np.ndarray:
    """Rotation by ``angle`` (...,) rad about the coordinate axis ``k`` (0 = x, 1 = y, 2 = z) ->
    (..., 3, 3); for k = 1 it is :func:`maggen.rotations.rot_up` exactly."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    i, j = _PLANE[k]
    R = np.zeros(a.shape + (3, 3))
    R[..., k, k] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., j, i] = s
    R[..., i, j] = -s
    return R


def rot_about(axis: np.ndarray, angle) -> np.ndarray:
    """:func:`maggen.rotations.axis_angle_matrix` for a fixed (3,) axis; a coordinate axis (±x, ±y,
    ±z) goes through :func:`rot_axis`."""
    ax = np.asarray(axis, dtype=float)
    if ax.shape == (3,):
        nz = np.flatnonzero(ax)
        if nz.size == 1:
            k = int(nz[0])
            return rot_axis(k, np.asarray(angle, dtype=float) if ax[k] > 0 else -np.asarray(angle, dtype=float))
    return axis_angle_matrix(ax, angle)
