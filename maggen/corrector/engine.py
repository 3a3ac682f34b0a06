"""A float32 streaming engine for a trained YawCorrector: one frame in, angles out.

torch's ``nn.LSTM`` at batch 1 spends most of its time in per-call overhead (about 1,300 frames/s
on one core). Here each LSTM layer is one fused matrix–vector product over ``[x; h]`` for all four
gates, written into preallocated buffers; the input normalisation is folded into the first layer,
and the three sigmoid gates are pre-scaled by ½ so that one ``tanh`` serves all four gates
(σ(z) = ½ + ½·tanh(z/2)). The whole step is one compiled call (``_lstm.lstm_step_into``); the
numpy formulation it replaced is kept as :meth:`NumpyCorrectorEngine.step_raw_numpy`, the
reference of the tests. The result matches the torch module to float32 rounding.
"""
from __future__ import annotations

import numpy as np
import torch

from ._lstm import lstm_step_into
from .model import YawCorrector, decode_head_np


class NumpyCorrectorEngine:
    """Streaming inference of a :class:`YawCorrector`, batch 1, float32, hidden state kept.

    ``step(x (63,)) -> delta (5,) rad``; ``reset()`` clears the state; ``state``/``set_state``
    read and restore the hidden state ``(h, c)`` as ``(layers, hidden)`` arrays, so a stream can be
    split and resumed with identical output.
    """

    def __init__(self, model: YawCorrector):
        c = model.config
        self.head = c.head
        self.hidden = H = c.hidden
        self.layers = c.lstm_layers
        self.n_leaves = c.n_leaves
        sd = {k: v.detach().cpu().double().numpy() for k, v in model.state_dict().items()}
        mean, std = sd["x_mean"], sd["x_std"]
        W0, b0 = sd["linear_in.weight"], sd["linear_in.bias"]
        # (x − m)/s → W0: W0/s x + (b0 − W0 m/s); folded in float64, stored float32.
        self.W_in = np.ascontiguousarray((W0 / std[None, :]).astype(np.float32))
        self.b_in = (b0 - W0 @ (mean / std)).astype(np.float32)
        # torch's gate rows are i, f, g, o; reorder to i, f, o, g so the three sigmoid gates are one
        # contiguous block, pre-scaled by ½ for σ(z) = ½ + ½·tanh(z/2).
        perm = np.concatenate([np.arange(0, 2 * H), np.arange(3 * H, 4 * H), np.arange(2 * H, 3 * H)])
        scale = np.ones(4 * H)
        scale[: 3 * H] = 0.5
        self.W = []
        self.b = []
        for layer in range(self.layers):
            Wl = np.concatenate([sd[f"lstm.weight_ih_l{layer}"], sd[f"lstm.weight_hh_l{layer}"]], axis=1)[perm]
            bl = (sd[f"lstm.bias_ih_l{layer}"] + sd[f"lstm.bias_hh_l{layer}"])[perm]
            self.W.append((Wl * scale[:, None]).astype(np.float32))
            self.b.append((bl * scale).astype(np.float32))
        # Every layer's gate matrix is (4H, 2H) (the input layer has width H too): one stacked
        # array for the compiled step; self.W / self.b are views of it.
        self._W = np.ascontiguousarray(np.stack(self.W))
        self._b = np.ascontiguousarray(np.stack(self.b))
        self.W = list(self._W)
        self.b = list(self._b)
        self.W_out = np.ascontiguousarray(sd["linear_out.weight"].astype(np.float32))
        self.b_out = sd["linear_out.bias"].astype(np.float32)
        # Per-layer [input; h] buffers: layer l reads the previous layer's h as its input.
        self._xh2 = np.zeros((self.layers, 2 * H), np.float32)
        self._xh = list(self._xh2)
        self._c = np.zeros((self.layers, H), np.float32)
        self._z = np.empty(4 * H, np.float32)
        self._a = np.empty(H, np.float32)
        self._tmp = np.empty(H, np.float32)
        self._out = np.empty(self.W_out.shape[0], np.float32)

    def reset(self) -> None:
        for xh in self._xh:
            xh[:] = 0.0
        self._c[:] = 0.0

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        H = self.hidden
        h = np.stack([xh[H:] for xh in self._xh])
        return h.copy(), self._c.copy()

    def set_state(self, h: np.ndarray, c: np.ndarray) -> None:
        H = self.hidden
        for layer in range(self.layers):
            self._xh[layer][H:] = h[layer]
        self._c[:] = c

    def step_raw(self, x: np.ndarray) -> np.ndarray:
        """Raw head output (n_outputs,) float32 for one frame of raw features (63,).

        The returned array is the engine's own buffer, overwritten by the next step.
        """
        if x.dtype != np.float32 or not x.flags.c_contiguous:
            x = np.ascontiguousarray(x, dtype=np.float32)
        lstm_step_into(x, self.W_in, self.b_in, self._W, self._b, self._xh2, self._c, self._z, self.W_out,
                       self.b_out, self._out)
        return self._out

    def step_raw_numpy(self, x: np.ndarray) -> np.ndarray:
        """:meth:`step_raw` as numpy calls (the formulation the compiled step replaced; same state)."""
        H = self.hidden
        z, a, tmp = self._z, self._a, self._tmp
        xh0 = self._xh[0]
        np.dot(self.W_in, x.astype(np.float32, copy=False), out=a)
        a += self.b_in
        np.maximum(a, 0.0, out=xh0[:H])
        for layer in range(self.layers):
            xh = self._xh[layer]
            np.dot(self.W[layer], xh, out=z)
            z += self.b[layer]
            np.tanh(z, out=z)
            sig = z[:3 * H]
            sig *= 0.5
            sig += 0.5
            i, f, o, g = z[:H], z[H:2 * H], z[2 * H:3 * H], z[3 * H:]
            c = self._c[layer]
            c *= f
            np.multiply(i, g, out=tmp)
            c += tmp
            np.tanh(c, out=tmp)
            # h goes into this layer's [x; h] buffer (recurrence) and the next layer's input slot.
            np.multiply(o, tmp, out=xh[H:])
            if layer + 1 < self.layers:
                self._xh[layer + 1][:H] = xh[H:]
        np.dot(self.W_out, self._xh[-1][H:], out=self._out)
        self._out += self.b_out
        return self._out

    def step(self, x: np.ndarray) -> np.ndarray:
        """Relative leaf yaw errors (n_leaves,) float64 rad for one frame of raw features (63,)."""
        return decode_head_np(self.step_raw(x).astype(np.float64), self.head)

    def run(self, x: np.ndarray) -> np.ndarray:
        """Stream a whole sequence (T, 63) frame by frame -> (T, n_leaves) rad (state carries on)."""
        return np.stack([self.step(xi) for xi in np.asarray(x, np.float32)])


def torch_reference(model: YawCorrector, x: np.ndarray) -> np.ndarray:
    """Angles (T, n_leaves) from the torch module on one sequence (T, 63), eval mode."""
    was = model.training
    model.eval()
    with torch.no_grad():
        out, _ = model(torch.as_tensor(np.asarray(x, np.float32))[None])
        ang = model.decode(out)[0].double().numpy()
    model.train(was)
    return ang
