"""Fast standard-normal draws for the sensor noise (108 per frame, the IMU stage's largest cost).

numpy's ``Generator.standard_normal`` costs ~10 ns per float32 draw here (a bit-generator call
through a function pointer per number). This module draws the same distribution compiled in
one loop: 64-bit words from SplitMix64's mixing function (Steele, Lea & Flood 2014; passes BigCrush) of a
counter started at the stream's seed, turned into N(0, 1) by the 256-layer ziggurat of Marsaglia &
Tsang (2000) — one word per draw on the fast path (≈ 99 %), exact tail and wedge rejection
otherwise; float32 draws take half a word each. 2.5× (float64) to 4× (float32) faster than
numpy; the values are a different sequence than numpy's for
the same seed, with the same distribution (tests/imu/test_imu_noise.py checks moments, tails,
whiteness and a Kolmogorov–Smirnov test).
"""
from __future__ import annotations

import math

import numba
import numpy as np

# Ziggurat of 256 layers for the standard normal density exp(−x²/2): R is the base layer's right
# edge and V the area of each layer (Marsaglia & Tsang 2000, Table 1).
_R = 3.6541528853610088
_V = 0.00492867323399
_M = float(2 ** 52)  # the fast path compares 52 random bits with k[i]


def _tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(k (256,) uint64, w (256,) float64, f (256,) float64) for the 52-bit ziggurat.

    Layer i spans x ∈ [0, x_i]; a 52-bit integer j gives x = j·w[i]; x is accepted at once when
    j < k[i] (x lies under layer i+1's edge, so under the density); ``f[i] = exp(−x_i²/2)``.
    """
    k = np.zeros(256, dtype=np.uint64)
    w = np.zeros(256)
    f = np.zeros(256)
    dn = tn = _R
    q = _V / math.exp(-0.5 * dn * dn)
    k[0] = np.uint64(int((dn / q) * _M))
    k[1] = np.uint64(0)
    w[0] = q / _M
    w[255] = dn / _M
    f[0] = 1.0
    f[255] = math.exp(-0.5 * dn * dn)
    for i in range(254, 0, -1):
        dn = math.sqrt(-2.0 * math.log(_V / dn + math.exp(-0.5 * dn * dn)))
        k[i + 1] = np.uint64(int((dn / tn) * _M))
        tn = dn
        f[i] = math.exp(-0.5 * dn * dn)
        w[i] = dn / _M
    return k, w, f


_K, _W, _F = _tables()


def _tables32() -> tuple[np.ndarray, np.ndarray]:
    """(k (256,) uint32, w (256,) float32): the same ziggurat for 23-bit magnitudes — the
    float32 draws, two per 64-bit word (the f table is shared: it depends only on the layers)."""
    m = float(2 ** 23)
    k = np.zeros(256, dtype=np.uint32)
    w = np.zeros(256, dtype=np.float32)
    dn = tn = _R
    q = _V / math.exp(-0.5 * dn * dn)
    k[0] = int((dn / q) * m)
    w[0] = q / m
    w[255] = dn / m
    for i in range(254, 0, -1):
        dn = math.sqrt(-2.0 * math.log(_V / dn + math.exp(-0.5 * dn * dn)))
        k[i + 1] = int((dn / tn) * m)
        tn = dn
        w[i] = dn / m
    return k, w


_K32, _W32 = _tables32()

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31 = np.uint64(30), np.uint64(27), np.uint64(31)
_S8, _S1, _S11 = np.uint64(8), np.uint64(1), np.uint64(11)
_LOW8 = np.uint64(0xFF)
_ONE = np.uint64(1)
_MANT52 = np.uint64(0x000FFFFFFFFFFFFF)
_INV53 = 1.0 / float(2 ** 53)
_SECOND = np.uint64(0xD1B54A32D192ED03)  # any odd constant: the rejection words' own counter


@numba.njit(cache=True, nogil=True, inline="always")
def _mix(z):  # pragma: no cover - compiled
    """SplitMix64's output function of one counter value (uint64 arithmetic wraps mod 2⁶⁴)."""
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@numba.njit(cache=True, nogil=True, inline="always")
def _tail(state):  # pragma: no cover - compiled
    """A draw |x| > R from the normal's tail (Marsaglia's exponential rejection), from the
    SplitMix64 counter ``state``. Returns (|x|, state)."""
    while True:
        state += _GAMMA
        u1 = np.float64(_mix(state) >> _S11) * _INV53
        state += _GAMMA
        u2 = np.float64(_mix(state) >> _S11) * _INV53
        xx = -math.log1p(-u1) / _R
        yy = -math.log1p(-u2)
        if yy + yy > xx * xx:
            return _R + xx, state


@numba.njit(cache=True, nogil=True)
def _slow(r, state, k, w, f):  # pragma: no cover - compiled
    """The ziggurat from a word ``r`` that missed the fast path: wedge or tail rejection, and new
    words from the SplitMix64 counter ``state`` until a draw is accepted. Returns (x, state)."""
    while True:
        idx = r & _LOW8
        r >>= _S8
        neg = (r & _ONE) != 0
        rabs = (r >> _S1) & _MANT52
        x = np.float64(rabs) * w[idx]
        if rabs < k[idx]:
            return (-x if neg else x), state
        if idx == 0:  # the base layer's tail beyond R
            t, state = _tail(state)
            return (-t if neg else t), state
        # the wedge between layers idx and idx−1: accept under the density
        state += _GAMMA
        u = np.float64(_mix(state) >> _S11) * _INV53
        if (f[idx - 1] - f[idx]) * u + f[idx] < math.exp(-0.5 * x * x):
            return (-x if neg else x), state
        state += _GAMMA
        r = _mix(state)


@numba.njit(cache=True, nogil=True)
def _fill(seed, out, k, w, f):  # pragma: no cover - compiled
    """Fill ``out`` (1-D, any float dtype) with N(0, 1) draws.

    Draw ``i`` starts from word ``mix(seed + (i+1)·γ)`` (counter-based, so the first pass is
    branch-free and vectorises); the ≈ 1 % that miss the fast path are finished in a second
    pass, in order, with words of a second counter started at ``mix(seed ^ K)`` — so the first
    k draws do not depend on how many are drawn.
    """
    n = out.shape[0]
    miss = np.empty(n, dtype=np.uint8)  # every entry written below
    for i in range(n):
        r = _mix(seed + np.uint64(i + 1) * _GAMMA)
        idx = r & _LOW8
        r >>= _S8
        rabs = (r >> _S1) & _MANT52
        x = np.float64(rabs) * w[idx]
        out[i] = -x if (r & _ONE) != 0 else x
        miss[i] = rabs >= k[idx]
    state = _mix(seed ^ _SECOND)
    for i in range(n):
        if miss[i]:
            x, state = _slow(_mix(seed + np.uint64(i + 1) * _GAMMA), state, k, w, f)
            out[i] = x


_LOW32 = np.uint64(0xFFFFFFFF)
_S32 = np.uint64(32)


@numba.njit(cache=True, nogil=True, inline="always")
def _word32(seed, i):  # pragma: no cover - compiled
    """The 32-bit word of float32 draw ``i``: half ``i % 2`` of ``mix(seed + (i//2 + 1)·γ)``."""
    r = _mix(seed + np.uint64(i // 2 + 1) * _GAMMA)
    return np.uint32((r >> (_S32 * np.uint64(i % 2))) & _LOW32)


@numba.njit(cache=True, nogil=True)
def _fill32(seed, out, k32, w32, k, w, f):  # pragma: no cover - compiled
    """Fill the float32 array ``out`` (1-D) with N(0, 1) draws, two per 64-bit word.

    A 32-bit word gives the layer (8 bits), the sign (1) and a 23-bit magnitude, as numpy's own
    float32 ziggurat. The ≈ 1.4 % that miss the fast path finish in a second pass, in order,
    with the wedge or tail test of that same draw, and on rejection a new draw from the
    float64 ziggurat — words of the second counter, as :func:`_fill`.
    """
    n = out.shape[0]
    miss = np.empty(n, dtype=np.uint8)  # every entry written below
    for j in range(n // 2):
        r = _mix(seed + np.uint64(j + 1) * _GAMMA)
        for h in range(2):
            u = np.uint32((r >> (_S32 * np.uint64(h))) & _LOW32)
            idx = u & np.uint32(0xFF)
            rabs = u >> np.uint32(9)
            x = np.float32(rabs) * w32[idx]
            out[2 * j + h] = -x if ((u >> np.uint32(8)) & np.uint32(1)) != 0 else x
            miss[2 * j + h] = rabs >= k32[idx]
    if n % 2:  # the last draw: the low half of one more word
        u = _word32(seed, n - 1)
        idx = u & np.uint32(0xFF)
        rabs = u >> np.uint32(9)
        x = np.float32(rabs) * w32[idx]
        out[n - 1] = -x if ((u >> np.uint32(8)) & np.uint32(1)) != 0 else x
        miss[n - 1] = rabs >= k32[idx]
    state = _mix(seed ^ _SECOND)
    for i in range(n):
        if not miss[i]:
            continue
        u = _word32(seed, i)
        idx = u & np.uint32(0xFF)
        neg = ((u >> np.uint32(8)) & np.uint32(1)) != 0
        x = np.float64(np.float32(u >> np.uint32(9)) * w32[idx])
        if idx == 0:  # tail beyond R
            v, state = _tail(state)
            out[i] = -v if neg else v
            continue
        state += _GAMMA
        uw = np.float64(_mix(state) >> _S11) * _INV53
        if (f[idx - 1] - f[idx]) * uw + f[idx] < math.exp(-0.5 * x * x):
            out[i] = -x if neg else x
        else:  # rejected: a new draw
            state += _GAMMA
            v, state = _slow(_mix(state), state, k, w, f)
            out[i] = v


def standard_normal(seed: int, shape, dtype=np.float32) -> np.ndarray:
    """Array of ``shape`` of independent N(0, 1) draws from the stream of ``seed`` (a 64-bit
    integer, e.g. from :func:`maggen._rng.derive_seed`). Same seed → same values, any machine;
    the first k draws do not depend on how many are drawn.

    ``dtype=np.float32`` (the sensor noise) uses 32-bit words, two draws per 64-bit word, with
    23-bit magnitudes (numpy's float32 resolution); float64 uses a 52-bit magnitude per word.
    The two dtypes give different sequences.
    """
    s = np.uint64(int(seed) & 0xFFFFFFFFFFFFFFFF)
    if np.dtype(dtype) == np.float32:
        out = np.empty(int(np.prod(shape)), dtype=np.float32)
        _fill32(s, out, _K32, _W32, _K, _W, _F)
    else:
        out = np.empty(int(np.prod(shape)), dtype=dtype)
        _fill(s, out, _K, _W, _F)
    return out.reshape(shape)
