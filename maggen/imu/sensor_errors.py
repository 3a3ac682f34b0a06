"""Drawing and applying the sensor errors of :class:`~maggen.imu.model.SensorModel`.

Each error component has its own random stream, derived from the seed and the component's name
(``maggen._rng.rng(seed, "imu", name)``; the per-sample noise from ``derive_seed(seed, "imu",
name)``): switching one error on or off, or changing its size, leaves every other component's
draws unchanged.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._rng import derive_seed, rng
from ._normal import standard_normal
from .model import SensorModel

SENSORS = ("acc", "gyr", "mag")


@dataclass(frozen=True)
class SensorErrors:
    """The constant (per-sequence) errors drawn for N IMUs: the truth a calibration would recover.

    Attributes
    ----------
    acc_gain, gyr_gain, mag_gain : (N, 3, 3) float64
        Gain matrices ``C`` (identity when the model has no scale, misalignment or soft-iron error).
        ``mag_gain`` includes the soft-iron matrix.
    acc_bias : (N, 3) float64, m/s², sensor frame
    gyr_bias : (N, 3) float64, rad/s, sensor frame
    mag_bias : (N, 3) float64, µT, sensor frame (the hard-iron offset)
    """

    acc_gain: np.ndarray
    gyr_gain: np.ndarray
    mag_gain: np.ndarray
    acc_bias: np.ndarray
    gyr_bias: np.ndarray
    mag_bias: np.ndarray

    def gain(self, sensor: str) -> np.ndarray:
        return getattr(self, f"{sensor}_gain")

    def bias(self, sensor: str) -> np.ndarray:
        return getattr(self, f"{sensor}_bias")


def draw_errors(model: SensorModel, n_imus: int, seed: int) -> SensorErrors:
    """Draw the constant errors of ``n_imus`` IMUs (independent per IMU, axis and component).

    Scale factors, misalignment couplings, soft-iron deviations and biases are zero-mean normal
    with the model's standard deviations; the soft-iron deviation is symmetrised (its diagonal and
    each off-diagonal pair share one draw) so ``W`` is a symmetric near-identity matrix.
    """
    n = int(n_imus)
    eye = np.broadcast_to(np.eye(3), (n, 3, 3))
    off = ~np.eye(3, dtype=bool)
    gains, biases = {}, {}
    for s in SENSORS:
        C = np.array(eye)
        sd_scale = getattr(model, f"{s}_scale")
        if sd_scale > 0:
            scale = 1.0 + sd_scale * rng(seed, "imu", s, "scale").standard_normal((n, 3))
            C = C * scale[:, None, :]                    # C · diag(1 + s)
        sd_mis = getattr(model, f"{s}_misalign")
        if sd_mis > 0:
            M = np.array(eye)
            M[:, off] = sd_mis * rng(seed, "imu", s, "misalign").standard_normal((n, 6))
            C = M @ C
        if s == "mag" and model.mag_soft_iron > 0:
            A = model.mag_soft_iron * rng(seed, "imu", s, "soft_iron").standard_normal((n, 3, 3))
            iu = np.triu_indices(3, 1)
            A[:, iu[1], iu[0]] = A[:, iu[0], iu[1]]      # symmetric: one draw per pair
            C = (eye + A) @ C
        gains[s] = C
        sd_bias = model.mag_hard_iron if s == "mag" else getattr(model, f"{s}_bias")
        biases[s] = (sd_bias * rng(seed, "imu", s, "bias").standard_normal((n, 3))
                     if sd_bias > 0 else np.zeros((n, 3)))
    return SensorErrors(
        acc_gain=gains["acc"], gyr_gain=gains["gyr"], mag_gain=gains["mag"],
        acc_bias=biases["acc"], gyr_bias=biases["gyr"], mag_bias=biases["mag"],
    )


def noise_draws(sensor: str, model: SensorModel, shape: tuple, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Standard-normal float32 draws of one sensor's bias random walk and white noise.

    Returns ``(steps, noise)``, each of ``shape`` (T, N, 3), or (0, N, 3) when that error is off;
    ``steps[0]`` is zeroed (``w(0) = 0``). Streams seeded ``derive_seed(seed, "imu", sensor,
    "bias_rw" | "noise")``, drawn by the compiled ziggurat of :mod:`maggen.imu._normal` (3.5× faster
    than numpy's generator; the same N(0, 1) distribution, a different sequence).
    """
    empty = np.zeros((0, *shape[1:]), dtype=np.float32)
    steps = noise = empty
    if getattr(model, f"{sensor}_bias_rw") > 0:
        steps = standard_normal(derive_seed(seed, "imu", sensor, "bias_rw"), shape, np.float32)
        steps[0] = 0.0
    if getattr(model, f"{sensor}_noise") > 0:
        noise = standard_normal(derive_seed(seed, "imu", sensor, "noise"), shape, np.float32)
    return steps, noise


def apply_errors(x: np.ndarray, sensor: str, model: SensorModel, errors: SensorErrors,
                 rate: float, seed: int) -> np.ndarray:
    """Measured signal ``C·x + b + w(t) + n(t)``, clipped to the full-scale range, of one sensor (readable path).

    :func:`maggen.imu.simulate` computes the same in a fused kernel; this is the reference.

    Parameters
    ----------
    x : (T, N, 3) float64 ideal signal, sensor frame (m/s², rad/s or µT), modified in place.
    sensor : ``"acc"``, ``"gyr"`` or ``"mag"``.
    model, errors : the error model and its per-sequence draws for these N IMUs.
    rate : sample rate, Hz (sets the random-walk step ``σ_rw / √rate``).
    seed : base seed; the noise streams are ``rng(seed, "imu", sensor, "noise" | "bias_rw")``.

    Returns
    -------
    (T, N, 3) float64, the same array as ``x``.
    """
    C = errors.gain(sensor)
    if not np.array_equal(C, np.broadcast_to(np.eye(3), C.shape)):
        x[:] = (x[..., None, :] @ np.swapaxes(C, -1, -2))[..., 0, :]
    b = errors.bias(sensor)
    if np.any(b):
        x += b
    steps, noise = noise_draws(sensor, model, x.shape, seed)
    sd_rw = getattr(model, f"{sensor}_bias_rw")
    if sd_rw > 0:
        w = np.cumsum(steps * np.float64(sd_rw / np.sqrt(float(rate))), axis=0)
        x += w
    sd_n = getattr(model, f"{sensor}_noise")
    if sd_n > 0:
        x += noise * np.float64(sd_n)        # float64 product, as the fused kernel
    full_scale = getattr(model, f"{sensor}_range")
    if full_scale > 0:
        np.clip(x, -full_scale, full_scale, out=x)
    return x
