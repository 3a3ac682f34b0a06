"""Magnetic-disturbance detectors: the per-IMU norm test (k = 1) and the pose-aware test (paper Sec. 4.1.1).

For IMU i at frame t the k nearest IMUs (itself included) are found from the positions of the
detector joints (wrists, knees, head, pelvis — :data:`maggen.constants.DETECTOR_JOINTS`, one per
IMU in IMU order) in the *previous* frame's pose; the magnetometer of i is used only if every one
of the k normalised magnitudes is within ``[1 − eps, 1 + eps]``. k = 6 is a global test.

In the synthetic pipeline the positions are the ground-truth previous pose (a stand-in for the
poser's estimate, which is what the method feeds back); at frame 0 there is no previous pose and a
standing T-pose (:data:`REST_DETECTOR_POS`) is used instead of the released code's all-zero pose.
Everything is vectorised over frames: the detector does not depend on the filter's state.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..errors import InputError
from .gates import mag_deviation
from .params import DetectorParams

#: Detector-joint positions (m, Y up, body facing +Z, left = +X) of a standing T-pose relative to
#: the pelvis, in IMU order: left wrist, right wrist, left knee, right knee, head, pelvis.
#: Approximately SMPL's mean-shape rest joints.
REST_DETECTOR_POS = np.array([
    [0.67, 0.44, -0.06],
    [-0.67, 0.44, -0.06],
    [0.11, -0.38, -0.01],
    [-0.11, -0.38, -0.01],
    [0.00, 0.51, -0.03],
    [0.00, 0.00, 0.00],
])


def nearest_imus(pos: np.ndarray, k: int) -> np.ndarray:
    """Indices (..., 6, k) of each IMU's k nearest IMUs (itself first) from positions (..., 6, 3).

    Ties are broken by IMU order, so the result is deterministic.
    """
    pos = np.asarray(pos, dtype=np.float64)
    d = np.linalg.norm(pos[..., :, None, :] - pos[..., None, :, :], axis=-1)   # (..., 6, 6)
    eye = np.eye(pos.shape[-2], dtype=bool)
    d = np.where(eye, -1.0, d)            # itself always first, even with coincident positions
    return np.argsort(d, axis=-1, kind="stable")[..., :k]


@njit(cache=True, nogil=True)
def _neighbourhood_max(dev, pos, rest, k, out):
    """out (T, n) <- max of dev (T, n) over each IMU's k nearest IMUs in the previous frame's pose.

    Frame t's neighbourhoods come from ``pos[t − 1]`` (frame 0 from ``rest`` (n, 3)), exactly as
    :func:`nearest_imus` on :func:`previous_pose` would choose them: the same distances
    (``sqrt((dx² + dy²) + dz²)``, numpy's order), ties broken by IMU order, the IMU itself first.
    One pass over the frames without the (T, 6, 6) distance and index temporaries.
    """
    T, n = dev.shape
    d = np.empty((n, n))
    for t in range(T):
        P = rest if t == 0 else pos[t - 1]
        for a in range(n):
            for b in range(a + 1, n):
                x = P[a, 0] - P[b, 0]
                y = P[a, 1] - P[b, 1]
                z = P[a, 2] - P[b, 2]
                v = math.sqrt((x * x + y * y) + z * z)
                d[a, b] = v
                d[b, a] = v
        for i in range(n):
            # k − 1 passes of "nearest not yet taken" (strict <: the lower index wins a tie)
            w = dev[t, i]
            taken = 1 << i
            for _ in range(k - 1):
                best, dbest = -1, 0.0
                for j in range(n):
                    if not (taken >> j) & 1 and (best < 0 or d[i, j] < dbest):
                        best, dbest = j, d[i, j]
                taken |= 1 << best
                if dev[t, best] > w:
                    w = dev[t, best]
            out[t, i] = w


def previous_pose(neighbour_pos: np.ndarray, rest_pos: np.ndarray | None = None) -> np.ndarray:
    """Positions (T, 6, 3) the detector uses at each frame: frame t−1's, the rest pose at frame 0."""
    rest = REST_DETECTOR_POS if rest_pos is None else np.asarray(rest_pos, dtype=np.float64)
    prev = np.empty_like(neighbour_pos, dtype=np.float64)
    prev[0] = rest
    prev[1:] = neighbour_pos[:-1]
    return prev


def neighbourhood_scores(dev: np.ndarray, prev_pos: np.ndarray | None, k: int, eps: float) -> np.ndarray:
    """Scores (T, 6) ``max_{j ∈ N_k(i)} dev_j / eps``; the magnetometer of i is used where score <= 1.

    Parameters
    ----------
    dev : (T, 6) deviations of the normalised magnitudes from 1 (``gates.mag_deviation``).
    prev_pos : (T, 6, 3) positions the neighbourhoods come from (m), or None for k = 1 or 6.
    """
    dev = np.asarray(dev, dtype=np.float64)
    if k == 1:
        worst = dev
    elif k >= dev.shape[1]:
        worst = np.repeat(dev.max(axis=1, keepdims=True), dev.shape[1], axis=1)
    else:
        if prev_pos is None:
            raise InputError(f"neighbour_pos is required for the pose-aware detector (k = {k})")
        prev_pos = np.ascontiguousarray(prev_pos, dtype=np.float64)
        worst = np.empty_like(dev)
        # frame t's positions are prev_pos[t]: pass them shifted by one (rest = prev_pos[0])
        _neighbourhood_max(np.ascontiguousarray(dev), prev_pos[1:], prev_pos[0], int(k), worst)
    if np.isinf(eps):
        return np.zeros_like(worst)
    return worst / eps


def detect(mag_norm: np.ndarray, neighbour_pos: np.ndarray | None, detector: DetectorParams,
           rest_pos: np.ndarray | None = None,
           history: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Run a detector over a sequence.

    Parameters
    ----------
    mag_norm : (T, 6, 3) magnetometer / Earth-field magnitude, sensor frame.
    neighbour_pos : (T, 6, 3) detector-joint positions (m, any common origin, e.g. the pelvis),
        or None (allowed for k = 1 and k = 6).
    detector : :class:`DetectorParams`.
    rest_pos : (6, 3) positions used at frame 0 (default :data:`REST_DETECTOR_POS`).
    history : (h, 6) previous samples' ``| |m| − 1 |`` (for the "released" window when resuming).

    Returns
    -------
    flags : (T, 6) bool, magnetometer allowed.
    score : (T, 6) float, ``max dev / eps`` over the neighbourhood (0 for ``eps = inf``).
    """
    mag_norm = np.asarray(mag_norm, dtype=np.float64)
    if mag_norm.ndim != 3 or mag_norm.shape[2] != 3:
        raise InputError(f"mag_norm has shape {mag_norm.shape}, expected (T, 6, 3)")
    dev = mag_deviation(mag_norm, detector, history)
    return flags_and_scores(dev, neighbour_pos, detector, rest_pos)


def flags_and_scores(dev: np.ndarray, neighbour_pos: np.ndarray | None, detector: DetectorParams,
                     rest_pos: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`detect` from precomputed deviations ``dev`` (T, 6) (``gates.mag_deviation``).

    Several detectors that share ``gating`` and ``window`` share ``dev``; the neighbourhoods are
    taken from ``neighbour_pos`` (T, 6, 3) shifted by one frame (``rest_pos`` at frame 0) without
    building the shifted copy.
    """
    dev = np.ascontiguousarray(dev, dtype=np.float64)
    k, eps = int(detector.k), float(detector.eps)
    if neighbour_pos is not None and 1 < k < dev.shape[1]:
        rest = REST_DETECTOR_POS if rest_pos is None else np.asarray(rest_pos, dtype=np.float64)
        worst = np.empty_like(dev)
        _neighbourhood_max(dev, np.ascontiguousarray(neighbour_pos, dtype=np.float64),
                           np.ascontiguousarray(rest), k, worst)
        score = np.zeros_like(worst) if math.isinf(eps) else worst / eps
    else:
        score = neighbourhood_scores(dev, None, k, eps)
    flags = (score <= 1.0) & bool(detector.use_mag)
    return flags, score
