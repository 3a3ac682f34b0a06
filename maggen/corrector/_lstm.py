"""Compiled float32 step of the streaming YawCorrector: input layer, stacked LSTM cells, head.

At batch 1 a frame is three matrix–vector products over ~1 M weights plus a few thousand
element-wise operations. Written as numpy calls, the element-wise part costs some twenty calls'
overhead per frame; here the whole step is one call. The matrix–vector products are plain loops
over contiguous rows, which LLVM vectorises (``fastmath`` allows the reassociated sums, so the
results differ from BLAS only in float32 summation order). numba has no vectorised ``tanh``
without Intel's SVML, and a scalar libm call per element would cost more than the products; so
``_tanh`` is a rational approximation (odd degree-13 numerator over even degree-6 denominator, the
form Eigen uses), within a few float32 ulps of the true tanh over the whole line (tested).
"""
from __future__ import annotations

import numpy as np
from numba import njit

# tanh(x) ≈ x·P(x²)/Q(x²) on |x| ≤ _CLAMP (beyond it tanh rounds to ±1 in float32).
_CLAMP = np.float32(7.90531110763549805)
_A1 = np.float32(4.89352455891786e-03)
_A3 = np.float32(6.37261928875436e-04)
_A5 = np.float32(1.48572235717979e-05)
_A7 = np.float32(5.12229709037114e-08)
_A9 = np.float32(-8.60467152213735e-11)
_A11 = np.float32(2.00018790482477e-13)
_A13 = np.float32(-2.76076847742355e-16)
_B0 = np.float32(4.89352518554385e-03)
_B2 = np.float32(2.26843463243900e-03)
#: LLVM's fast-math flags without ``nnan``/``ninf``: sums may be reassociated (vectorised), but a
#: NaN in the input must come out as NaN, as in the batch (torch) path, not vanish in a comparison.
_FAST = {"reassoc", "contract", "nsz", "arcp", "afn"}
_B4 = np.float32(1.18534705686654e-04)
_B6 = np.float32(1.19825839466702e-06)


@njit(cache=True, nogil=True, fastmath=_FAST, error_model="numpy", inline="always")
def _tanh(x):
    """float32 tanh of a float32 scalar (rational approximation, branch-free, vectorisable)."""
    x = -_CLAMP if x < -_CLAMP else (_CLAMP if x > _CLAMP else x)  # two selects: NaN stays NaN
    x2 = x * x
    p = x2 * _A13 + _A11
    p = x2 * p + _A9
    p = x2 * p + _A7
    p = x2 * p + _A5
    p = x2 * p + _A3
    p = x2 * p + _A1
    p = x * p
    q = x2 * _B6 + _B4
    q = x2 * q + _B2
    q = x2 * q + _B0
    return p / q


@njit(cache=True, nogil=True, fastmath=_FAST, error_model="numpy")
def tanh_into(x, out):
    """out[i] = tanh(x[i]) for float32 arrays (1-D); the kernel's tanh, exposed for tests."""
    for i in range(x.shape[0]):
        out[i] = _tanh(x[i])


@njit(cache=True, nogil=True, fastmath=_FAST, error_model="numpy")
def _matvec_into(W, x, b, out):
    """out = W x + b, W (n, m) C-contiguous float32, x (m,), b (n,)."""
    n, m = W.shape
    for i in range(n):
        s = np.float32(0.0)
        for j in range(m):
            s += W[i, j] * x[j]
        out[i] = s + b[i]


@njit(cache=True, nogil=True, fastmath=_FAST, error_model="numpy")
def lstm_step_into(x, W_in, b_in, W, b, xh, c, z, W_out, b_out, out):
    """One frame of the network, all float32, state updated in place.

    x (n_in,) normalised-folded raw features; W_in (H, n_in), b_in (H,): input layer (ReLU);
    W (L, 4H, 2H), b (L, 4H): each LSTM layer's gates over ``[input; h]`` in the order i, f, o, g,
    the sigmoid rows pre-scaled by ½ (σ(z) = ½ + ½·tanh(z/2)); xh (L, 2H): per layer
    ``[input; h]``, the recurrent h in the second half; c (L, H): cell states; z (4H,) scratch;
    W_out (n_out, H), b_out (n_out,): the head; out (n_out,) receives the raw head output.
    """
    L, H4, _ = W.shape
    H = H4 // 4
    n_in = x.shape[0]
    for i in range(H):
        s = np.float32(0.0)
        for j in range(n_in):
            s += W_in[i, j] * x[j]
        s += b_in[i]
        xh[0, i] = np.float32(0.0) if s <= np.float32(0.0) else s  # ReLU that keeps NaN
    half = np.float32(0.5)
    for layer in range(L):
        _matvec_into(W[layer], xh[layer], b[layer], z)
        for k in range(H4):
            z[k] = _tanh(z[k])
        for k in range(H):
            ig = half + half * z[k]
            fg = half + half * z[H + k]
            og = half + half * z[2 * H + k]
            cc = fg * c[layer, k] + ig * z[3 * H + k]
            c[layer, k] = cc
            h = og * _tanh(cc)
            xh[layer, H + k] = h
            if layer + 1 < L:
                xh[layer + 1, k] = h
    _matvec_into(W_out, xh[L - 1, H:], b_out, out)
