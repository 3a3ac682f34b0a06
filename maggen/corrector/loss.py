"""Wrap-aware losses on angles (rad). All return a scalar mean over every element."""
from __future__ import annotations

import torch


def wrap_t(a: torch.Tensor) -> torch.Tensor:
    """Wrap angles (rad) to [−π, π) (differentiable almost everywhere)."""
    return torch.remainder(a + torch.pi, 2 * torch.pi) - torch.pi


def wrapped_l2(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Mean of wrap(pred − target)², rad². The paper's L2 on Δ, with the 2π seam removed."""
    return torch.mean(wrap_t(pred - target) ** 2)


def one_minus_cos(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Mean of 1 − cos(pred − target): ≈ ½·err² for small errors, periodic, bounded."""
    return torch.mean(1.0 - torch.cos(pred - target))


def chord(out: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Squared distance between the raw (cos, sin) head output and the target's unit point.

    ``out`` (..., 2n) in the ``[cos.., sin..]`` layout, ``target`` (..., n) rad. Summed over the
    two components and averaged over angles, so for unit-norm outputs it equals 2·(1 − cos err).
    """
    n = target.shape[-1]
    return torch.mean((out[..., :n] - torch.cos(target)) ** 2 + (out[..., n:] - torch.sin(target)) ** 2)


def chord_abs(out: torch.Tensor, target: torch.Tensor, eps: float = 1e-6) -> torch.Tensor:
    """Mean distance (not squared) between the (cos, sin) head output and the target's unit point.

    For unit-norm outputs it is 2|sin(err/2)| ≈ |err|: an L1 loss, whose minimiser is the
    conditional median rather than the mean — the evaluation scores the mean *absolute* error, and
    a squared loss lets the few frames with very large errors pull every prediction. ``eps`` (in
    the square root) keeps the gradient finite at zero error.
    """
    n = target.shape[-1]
    d2 = (out[..., :n] - torch.cos(target)) ** 2 + (out[..., n:] - torch.sin(target)) ** 2
    return torch.mean(torch.sqrt(d2 + eps))


def corrector_loss(name: str, out: torch.Tensor, target: torch.Tensor, head: str) -> torch.Tensor:
    """The training loss ``name`` for raw head output ``out`` and target angles (rad)."""
    from .model import decode_head

    if name == "chord":
        if head != "cossin":
            return 2.0 * one_minus_cos(decode_head(out, head), target)
        return chord(out, target)
    if name == "chord_abs":
        if head != "cossin":
            return torch.mean(torch.sqrt(2.0 * (1.0 - torch.cos(decode_head(out, head) - target)) + 1e-6))
        return chord_abs(out, target)
    pred = decode_head(out, head) if head == "cossin" else out
    if name == "wrapped_l2":
        return wrapped_l2(pred, target)
    return one_minus_cos(pred, target)
