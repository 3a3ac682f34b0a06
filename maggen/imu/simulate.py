"""``simulate``: raw accelerometer, gyroscope and magnetometer streams of body-worn IMUs."""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..constants import GRAVITY
from ..errors import InputError
from . import _kernels
from .ideal import rotation_increment
from .model import SensorModel
from .sensor_errors import SENSORS, SensorErrors, draw_errors, noise_draws
from .timing import timestamps

#: Fewest frames a trajectory may have (the one-sided acceleration stencil needs four).
MIN_FRAMES = 4
#: Largest deviation from orthonormality (max |RᵀR − I|, and |det R − 1|) accepted in R_GS.
ROTATION_TOL = 1e-4


@dataclass(frozen=True)
class RawIMU:
    """Raw sensor streams of N IMUs, frame-aligned with the trajectory they came from.

    Attributes
    ----------
    acc : (T, N, 3) m/s², sensor frame: specific force with sensor errors.
    gyr : (T, N, 3) rad/s, sensor frame: angular velocity with sensor errors.
    mag : (T, N, 3) µT, sensor frame: magnetic field with sensor errors.
    t : (T,) float64, s: reported timestamps (jittered, rounded, repeated at lost frames).
    delivered : (T,) int64: the frame whose readings each frame delivers (``i`` when fresh, an earlier
        frame when the frame was lost and delivered as a duplicate).
    errors : the per-sequence constant errors drawn for these IMUs (calibration truth).
    """

    acc: np.ndarray
    gyr: np.ndarray
    mag: np.ndarray
    t: np.ndarray
    delivered: np.ndarray
    errors: SensorErrors

    @property
    def fresh(self) -> np.ndarray:
        """(T,) bool: True where the frame delivers a new sample, False at duplicates."""
        return self.delivered == np.arange(self.delivered.shape[0])


def simulate(R_GS: np.ndarray, pos: np.ndarray, B_world: np.ndarray, rate: float,
             model: SensorModel, seed: int, gravity: np.ndarray = GRAVITY,
             *, dtype: type = np.float64, t0: float = 0.0, source: str = "trajectory") -> RawIMU:
    """Raw measurements of N IMUs moving along a 6-DoF trajectory through a magnetic field.

    Ideal signals (:mod:`maggen.imu.ideal`): ``a_S = R_GSᵀ (p̈ − g)``, ``ω_t = Log(R_tᵀ R_{t+1})·rate``,
    ``m_S = R_GSᵀ B``; then the sensor errors of ``model`` (:mod:`maggen.imu.model`) and the
    stream's timing (:func:`maggen.imu.timing.timestamps`).

    Parameters
    ----------
    R_GS : (T, N, 3, 3) sensor-to-world rotations (N = 6 in IMU order for a body), T >= 4.
    pos : (T, N, 3) sensor positions, m, world frame (from a smooth resampler: accelerations are
        finite differences).
    B_world : (T, N, 3) total magnetic field at each sensor, µT, world frame (Earth + sources).
    rate : sample rate, Hz (> 0).
    model : sensor errors: ``SensorModel()`` is the method's noise, ``SensorModel.clean()`` gives
        the ideal signals and regular timestamps.
    seed : seed of every random draw (noise, biases, timing), each from its own named stream.
    gravity : (3,) gravity vector, m/s², world frame.
    dtype : float dtype of ``acc``, ``gyr``, ``mag`` (computed in float64; ``np.float32`` for shards).
    t0 : timestamp of frame 0, s.
    source : name of the input in error messages (e.g. the motion file).

    Returns
    -------
    RawIMU with ``acc``, ``gyr``, ``mag`` (T, N, 3) in ``dtype`` and ``t`` (T,) float64.

    Raises
    ------
    InputError
        Shapes that disagree, fewer than 4 frames, NaN/inf, rotations that are not orthonormal,
        a non-positive rate.
    """
    if not isinstance(model, SensorModel):
        raise InputError(f"model is {type(model).__name__}, expected a maggen.imu.SensorModel", source)
    R_GS, pos, B_world, rate, gravity = _validate(R_GS, pos, B_world, rate, gravity, dtype, source)
    T, n = pos.shape[:2]

    ideal = {s: np.empty((T, n, 3)) for s in SENSORS}
    ortho = np.empty((T, n))
    big = np.zeros((T, n), dtype=bool)
    _kernels.ideal_signals(R_GS, pos, B_world, rate, gravity,
                           ideal["acc"], ideal["gyr"], ideal["mag"], ortho, big)
    _check_rotations(ortho, source)
    if big[:-1].any():                  # rare huge increments: general logarithm (see ideal.py)
        f, k = np.nonzero(big[:-1])
        ideal["gyr"][f, k] = rotation_increment(R_GS[f, k], R_GS[f + 1, k]) * rate
        ideal["gyr"][-1] = ideal["gyr"][-2]

    t, src = timestamps(T, rate, model, seed, t0=t0)
    errors = draw_errors(model, n, seed)
    lossless = bool(np.array_equal(src, np.arange(T)))
    out = {}
    for s in SENSORS:
        steps, noise = noise_draws(s, model, (T, n, 3), seed)
        y = np.empty((T, n, 3), dtype=dtype if lossless else np.float64)
        _kernels.apply_errors(ideal[s], errors.gain(s), errors.bias(s),
                              steps, getattr(model, f"{s}_bias_rw") / np.sqrt(rate),
                              noise, getattr(model, f"{s}_noise"), getattr(model, f"{s}_range"), y)
        out[s] = y if lossless else y[src].astype(dtype, copy=False)   # lost frames: duplicates
    return RawIMU(acc=out["acc"], gyr=out["gyr"], mag=out["mag"], t=t, delivered=src, errors=errors)


def _validate(R_GS, pos, B_world, rate, gravity, dtype, source):
    R_GS = np.asarray(R_GS, dtype=np.float64)
    pos = np.asarray(pos, dtype=np.float64)
    B_world = np.asarray(B_world, dtype=np.float64)
    gravity = np.asarray(gravity, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[-1] != 3:
        raise InputError(f"positions have shape {pos.shape}, expected (T, N, 3) m", source)
    T, n = pos.shape[:2]
    if R_GS.shape != (T, n, 3, 3):
        raise InputError(f"rotations have shape {R_GS.shape}, expected {(T, n, 3, 3)} to match positions {pos.shape}", source)
    if B_world.shape != (T, n, 3):
        raise InputError(f"field has shape {B_world.shape}, expected {(T, n, 3)} µT to match positions {pos.shape}", source)
    if gravity.shape != (3,) or not np.all(np.isfinite(gravity)):
        raise InputError(f"gravity {gravity!r} is not a finite (3,) vector in m/s²", source)
    if T < MIN_FRAMES:
        raise InputError(f"trajectory has {T} frames, expected at least {MIN_FRAMES}", source)
    try:
        rate = float(rate)
    except (TypeError, ValueError):
        raise InputError(f"rate {rate!r} is not a number (Hz)", source) from None
    if not np.isfinite(rate) or rate <= 0:
        raise InputError(f"rate {rate!r} Hz, expected a finite rate > 0", source)
    for name, a in (("rotations", R_GS), ("positions", pos), ("field", B_world)):
        if not np.isfinite(a).all():
            bad = np.argwhere(~np.isfinite(a))[0]
            raise InputError(f"{name} contain NaN or inf (first at frame {bad[0]}, IMU {bad[1]})", source)
    if not np.issubdtype(np.dtype(dtype), np.floating):
        raise InputError(f"dtype {dtype!r} is not a float dtype", source)
    return (np.ascontiguousarray(R_GS), np.ascontiguousarray(pos), np.ascontiguousarray(B_world),
            rate, gravity)


def _check_rotations(ortho: np.ndarray, source: str) -> None:
    """Raise on the first rotation whose max(|RᵀR − I|, |det R − 1|) exceeds ROTATION_TOL."""
    bad = ortho > ROTATION_TOL
    if bad.any():
        f, k = np.argwhere(bad)[0]
        raise InputError(
            f"rotation at frame {f}, IMU {k} is not orthonormal with det +1 "
            f"(max(|RᵀR − I|, |det R − 1|) = {ortho[f, k]:.2e}, tolerance {ROTATION_TOL:g})", source)


def warm_up() -> None:
    """Load the simulator's numba kernels (from numba's cache, or compiled) once per process, so
    the first sequence of a worker does not pay for it: :func:`simulate` on 8 frames of one IMU
    with the method's noise, float32 and float64 output. Cheap after the first call."""
    _warm_up_once()


@functools.cache
def _warm_up_once() -> None:
    R = np.broadcast_to(np.eye(3), (8, 1, 3, 3))
    for dtype in (np.float32, np.float64):
        simulate(R, np.zeros((8, 1, 3)), np.ones((8, 1, 3)), 100.0, SensorModel(), 0, dtype=dtype)
