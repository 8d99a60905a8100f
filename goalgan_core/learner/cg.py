"""Pure numerics of TRPO: conjugate gradient and the backtracking line search."""

from __future__ import annotations

from typing import Callable

import torch


def conjugate_gradient(matvec: Callable[[torch.Tensor], torch.Tensor], b: torch.Tensor,
                       iters: int = 10, residual_tol: float = 1e-10) -> torch.Tensor:
    """Approximately solve ``A x = b`` for symmetric positive-definite A given as ``matvec``.

    Starts from x = 0 (as rllab) and stops early once the squared residual falls below the
    tolerance.
    """
    x = torch.zeros_like(b)
    r = b.clone()
    p = b.clone()
    rr = r @ r
    for _ in range(iters):
        if rr < residual_tol:
            break
        Ap = matvec(p)
        alpha = rr / (p @ Ap)
        x += alpha * p
        r -= alpha * Ap
        rr_new = r @ r
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x


def backtracking_line_search(evaluate: Callable[[torch.Tensor], tuple[float, float]], x0: torch.Tensor,
                             full_step: torch.Tensor, loss_before: float, max_kl: float,
                             ratio: float = 0.8, max_backtracks: int = 15) -> tuple[torch.Tensor, bool, int]:
    """Try ``x0 - ratio**k * full_step`` for k = 0, 1, ...; accept the first step that lowers the
    loss and keeps the KL within ``max_kl``. ``evaluate(x)`` returns (loss, kl) at parameters x.

    Returns (parameters, accepted, steps tried); on failure the parameters are ``x0`` (rollback).
    """
    for k in range(max_backtracks):
        x = x0 - (ratio**k) * full_step
        loss, kl = evaluate(x)
        if loss < loss_before and kl <= max_kl:
            return x, True, k + 1
    return x0.clone(), False, max_backtracks
