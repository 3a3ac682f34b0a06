"""Global readings and the YawCorrector's 63 root-relative inputs (paper Sec. 4.2.1).

Shared by the dataset stage (which stores the readings and builds windows) and the corrector
(which consumes them), so it lives below both.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .constants import GRAVITY, LEAF_IMUS, ROOT_IMU
from .errors import InputError

N_FEATURES = 63
FEATURE_LAYOUT = (
    ("gravity_root", 3),     # R_root^T · (0, -1, 0): unit gravity direction in the root IMU frame
    ("leaf_acc_root", 15),   # R_root^T (a_i - a_root), i = leaves in IMU order, m/s²
    ("leaf_ori_root", 45),   # R_root^T R_i, row-major 3x3, leaves in IMU order
)
# The compiled loop below hard-codes the IMU order (leaves 0..4, root 5; tests/test_conventions.py).


def global_readings(R_GS: np.ndarray, acc_S: np.ndarray, gyr_S: np.ndarray,
                    gravity: np.ndarray = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """Global readings from (estimated) orientations and raw sensor-frame signals.

    Parameters
    ----------
    R_GS : (..., 3, 3) sensor-to-global rotation (e.g. a filter's estimate).
    acc_S : (..., 3) specific force, m/s², sensor frame.
    gyr_S : (..., 3) angular velocity, rad/s, sensor frame.
    gravity : (3,) gravity vector, m/s², global frame (default (0, -9.81, 0)).

    Returns
    -------
    acc_G : (..., 3) free (gravity-removed) acceleration, m/s², global frame: ``R a_S + g``.
    gyr_G : (..., 3) angular velocity, rad/s, global frame: ``R ω_S``.
    """
    acc_G = np.einsum("...ij,...j->...i", R_GS, acc_S) + np.asarray(gravity, dtype=float)
    gyr_G = np.einsum("...ij,...j->...i", R_GS, gyr_S)
    return acc_G, gyr_G


@njit(cache=True, nogil=True, inline="always")
def _inputs_row(R, acc, t, out):
    """out[t] (63,) float32 <- the features of frame t of R (T, 6, 3, 3), acc (T, 6, 3), any float dtype.

    Computed in float64 (a float32 input is widened exactly), each sum in index order, then rounded
    to float32 once. (Kept in this module: numba's disk cache of a caller in another module would
    not notice a change here.)
    """
    for c in range(3):
        out[t, c] = -np.float64(R[t, 5, 1, c])                # R_rootᵀ (0, −1, 0)
    for k in range(5):
        d0 = np.float64(acc[t, k, 0]) - np.float64(acc[t, 5, 0])
        d1 = np.float64(acc[t, k, 1]) - np.float64(acc[t, 5, 1])
        d2 = np.float64(acc[t, k, 2]) - np.float64(acc[t, 5, 2])
        for c in range(3):                                     # (R_rootᵀ da_k)_c
            out[t, 3 + 3 * k + c] = (d0 * np.float64(R[t, 5, 0, c]) + d1 * np.float64(R[t, 5, 1, c])
                                     + d2 * np.float64(R[t, 5, 2, c]))
    for k in range(5):
        for a in range(3):                                     # (R_rootᵀ R_k)_ab
            r0 = np.float64(R[t, 5, 0, a])
            r1 = np.float64(R[t, 5, 1, a])
            r2 = np.float64(R[t, 5, 2, a])
            for b in range(3):
                out[t, 18 + 9 * k + 3 * a + b] = (r0 * np.float64(R[t, k, 0, b]) + r1 * np.float64(R[t, k, 1, b])
                                                  + r2 * np.float64(R[t, k, 2, b]))


@njit(cache=True, nogil=True)
def _inputs_all(R, acc, out):
    for t in range(R.shape[0]):
        _inputs_row(R, acc, t, out)


def corrector_inputs(R_G: np.ndarray, acc_G: np.ndarray) -> np.ndarray:
    """The 63 root-relative YawCorrector inputs per frame.

    Parameters
    ----------
    R_G : (T, 6, 3, 3) global orientations of the six IMUs (IMU order, root last).
    acc_G : (T, 6, 3) global free accelerations, m/s².

    Returns
    -------
    (T, 63) float32, laid out as :data:`FEATURE_LAYOUT`.
    """
    # One compiled pass (_inputs_row), in float64 whatever the input dtype: float32 arrays read
    # from a shard give the same numbers as their float64 originals, to the final rounding.
    R_G = np.asarray(R_G)
    acc_G = np.asarray(acc_G)
    if R_G.dtype not in (np.float32, np.float64):
        R_G = R_G.astype(np.float64)
    if acc_G.dtype not in (np.float32, np.float64):
        acc_G = acc_G.astype(np.float64)
    if R_G.ndim != 4 or R_G.shape[1:] != (6, 3, 3) or acc_G.shape != (R_G.shape[0], 6, 3):
        raise InputError(f"corrector_inputs: R_G {R_G.shape} and acc_G {acc_G.shape}, "
                         "expected (T, 6, 3, 3) and (T, 6, 3)")
    out = np.empty((R_G.shape[0], N_FEATURES), np.float32)
    _inputs_all(R_G, acc_G, out)
    return out


def corrector_inputs_numpy(R_G: np.ndarray, acc_G: np.ndarray) -> np.ndarray:
    """The previous, vectorised-numpy :func:`corrector_inputs` (batched matmuls), kept as the reference
    the compiled one is tested against (they agree to float32 rounding)."""
    R_G = np.asarray(R_G, dtype=np.float64)
    acc_G = np.asarray(acc_G, dtype=np.float64)
    T = R_G.shape[0]
    leaves = list(LEAF_IMUS)
    Rr = R_G[:, ROOT_IMU]                                            # (T, 3, 3)
    out = np.empty((T, N_FEATURES), np.float64)
    out[:, 0:3] = -Rr[:, 1, :]                                       # R_root^T (0, -1, 0)
    da = acc_G[:, leaves] - acc_G[:, ROOT_IMU:ROOT_IMU + 1]          # (T, 5, 3)
    out[:, 3:18] = np.matmul(da, Rr).reshape(T, 15)                  # rows: (R_root^T da_k)^T
    out[:, 18:63] = np.matmul(np.swapaxes(Rr, -1, -2)[:, None], R_G[:, leaves]).reshape(T, 45)
    return out.astype(np.float32)
