"""Batch-first forward kinematics and site skinning of an SMPL-topology skeleton.

Pure functions over arrays. The loops over frames and joints are compiled with numba (scalar
3 x 3 algebra over preallocated outputs); numpy's stacked ``matmul`` on 3 x 3 blocks is 10-20x
slower here because of its per-call and per-matrix overhead.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from ..constants import SMPL_PARENTS
from ..errors import InputError


@nb.njit(cache=True, nogil=True, inline="always")
def _fk_frame(local, root, rest, trans, parents, t, r, g, glob, pos):  # pragma: no cover - compiled
    # One frame of forward kinematics into glob[g], pos[t] (g = t, or 0 for a one-frame scratch).
    # ``root`` (T, 3, 3) replaces local[t, 0] when it has frames (a caller turning the whole motion
    # need not copy every joint's rotation).
    J = local.shape[1]
    src = root[t] if root.shape[0] > 0 else local[t, 0]
    for a in range(3):
        pos[t, 0, a] = rest[r, 0, a] + trans[t, a]
        for b in range(3):
            glob[g, 0, a, b] = src[a, b]
    for i in range(1, J):
        p = parents[i]
        o0 = rest[r, i, 0] - rest[r, p, 0]
        o1 = rest[r, i, 1] - rest[r, p, 1]
        o2 = rest[r, i, 2] - rest[r, p, 2]
        for a in range(3):
            g0 = glob[g, p, a, 0]
            g1 = glob[g, p, a, 1]
            g2 = glob[g, p, a, 2]
            pos[t, i, a] = pos[t, p, a] + g0 * o0 + g1 * o1 + g2 * o2
            for b in range(3):
                glob[g, i, a, b] = g0 * local[t, i, 0, b] + g1 * local[t, i, 1, b] + g2 * local[t, i, 2, b]


@nb.njit(cache=True, nogil=True)
def _fk_kernel(local, rest, trans, parents, glob, pos):  # pragma: no cover - compiled
    no_root = np.empty((0, 3, 3))
    per_frame_rest = rest.shape[0] > 1
    for t in range(local.shape[0]):
        _fk_frame(local, no_root, rest, trans, parents, t, t if per_frame_rest else 0, t, glob, pos)


@nb.njit(cache=True, nogil=True, inline="always")
def _skin_frame(glob, pos, rest_joints, points, idx, w, t, r, g, out):  # pragma: no cover - compiled
    # out[t, s] = sum_k w[s, k] * (glob[g, j] @ (points[r, s] - rest_joints[j]) + pos[t, j]), j = idx[s, k]
    S, K = points.shape[1], idx.shape[1]
    for s in range(S):
        x = 0.0
        y = 0.0
        z = 0.0
        for k in range(K):
            wk = w[s, k]
            if wk == 0.0:
                continue
            j = idx[s, k]
            d0 = points[r, s, 0] - rest_joints[j, 0]
            d1 = points[r, s, 1] - rest_joints[j, 1]
            d2 = points[r, s, 2] - rest_joints[j, 2]
            x += wk * (glob[g, j, 0, 0] * d0 + glob[g, j, 0, 1] * d1 + glob[g, j, 0, 2] * d2 + pos[t, j, 0])
            y += wk * (glob[g, j, 1, 0] * d0 + glob[g, j, 1, 1] * d1 + glob[g, j, 1, 2] * d2 + pos[t, j, 1])
            z += wk * (glob[g, j, 2, 0] * d0 + glob[g, j, 2, 1] * d1 + glob[g, j, 2, 2] * d2 + pos[t, j, 2])
        out[t, s, 0] = x
        out[t, s, 1] = y
        out[t, s, 2] = z


@nb.njit(cache=True, nogil=True)
def _skin_points_kernel(glob, pos, rest_joints, points, idx, w, out):  # pragma: no cover - compiled
    per_frame = points.shape[0] > 1
    for t in range(glob.shape[0]):
        _skin_frame(glob, pos, rest_joints, points, idx, w, t, t if per_frame else 0, t, out)


def _check_parents(parents: np.ndarray, J: int) -> np.ndarray:
    parents = np.asarray(parents, dtype=np.int64)
    if parents.shape != (J,) or parents[0] != -1 or np.any(parents[1:] < 0) or np.any(parents[1:] >= np.arange(1, J)):
        raise InputError(f"parents must be ({J},) with -1 first and each parent before its child, got {parents.tolist()}",
                         "forward_kinematics")
    return parents


def forward_kinematics(local_rot: np.ndarray, rest_joints: np.ndarray, trans: np.ndarray | None = None,
                       parents: np.ndarray = SMPL_PARENTS) -> tuple[np.ndarray, np.ndarray]:
    """Global joint rotations and positions from local (parent-relative) rotations.

    SMPL convention: joint ``i`` sits at ``rest_joints[i]`` in the rest pose; the root rotates about
    its own rest position and is then translated by ``trans``. With all local rotations identity
    and no translation the result is the rest pose: ``joints == rest_joints``.

    Parameters
    ----------
    local_rot : (T, J, 3, 3) rotation of each joint relative to its parent (root: relative to world).
    rest_joints : (J, 3) or (T, J, 3) rest-pose joint positions, m, world frame (Y-up).
    trans : (T, 3) root translation, m, world frame; zeros if None.
    parents : (J,) parent index of each joint, -1 for the root; parents precede children.

    Returns
    -------
    global_rot : (T, J, 3, 3) float64 joint-to-world rotations.
    joints : (T, J, 3) float64 joint positions, m, world frame.
    """
    local = np.ascontiguousarray(local_rot, dtype=np.float64)
    if local.ndim != 4 or local.shape[2:] != (3, 3):
        raise InputError(f"local_rot must be (T, J, 3, 3), got {local.shape}", "forward_kinematics")
    T, J = local.shape[:2]
    rest = np.ascontiguousarray(rest_joints, dtype=np.float64)
    if rest.shape == (J, 3):
        rest = rest[None]
    if rest.shape not in ((1, J, 3), (T, J, 3)):
        raise InputError(f"rest_joints must be ({J}, 3) or ({T}, {J}, 3), got {np.shape(rest_joints)}",
                         "forward_kinematics")
    tr = np.zeros((T, 3)) if trans is None else np.ascontiguousarray(trans, dtype=np.float64)
    if tr.shape != (T, 3):
        raise InputError(f"trans must be ({T}, 3), got {tr.shape}", "forward_kinematics")
    parents = _check_parents(parents, J)
    glob = np.empty((T, J, 3, 3))
    pos = np.empty((T, J, 3))
    _fk_kernel(local, rest, tr, parents, glob, pos)
    return glob, pos


def skin_points(global_rot: np.ndarray, joints: np.ndarray, rest_joints: np.ndarray, points: np.ndarray,
                joint_idx: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Linear-blend skinning of a few rest-pose points (the IMU sites), every frame.

    Parameters
    ----------
    global_rot, joints : (T, J, 3, 3), (T, J, 3) from :func:`forward_kinematics`.
    rest_joints : (J, 3) rest joint positions, m.
    points : (S, 3) or (T, S, 3) rest positions of the points, m, in the same rest frame (per frame
        when pose-corrective offsets move them).
    joint_idx, weights : (S, K) the K joints influencing each point and their weights (rows sum to 1;
        unused slots have weight 0).

    Returns
    -------
    (T, S, 3) float64 world positions, m.
    """
    g = np.ascontiguousarray(global_rot, dtype=np.float64)
    pts = np.asarray(points, dtype=np.float64)
    pts = pts[None] if pts.ndim == 2 else pts
    if pts.shape[0] not in (1, g.shape[0]) or pts.shape[2:] != (3,):
        raise InputError(f"points must be (S, 3) or ({g.shape[0]}, S, 3), got {np.shape(points)}", "skin_points")
    out = np.empty((g.shape[0], pts.shape[1], 3))
    _skin_points_kernel(g, np.ascontiguousarray(joints, dtype=np.float64),
                        np.ascontiguousarray(rest_joints, dtype=np.float64),
                        np.ascontiguousarray(pts),
                        np.ascontiguousarray(joint_idx, dtype=np.int64),
                        np.ascontiguousarray(weights, dtype=np.float64), out)
    return out
