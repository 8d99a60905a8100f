"""TRPO (Schulman et al., 2015) as in rllab: natural-gradient step within a KL trust region.

One update, read against the paper:
1. surrogate L(theta) = -mean[ pi_theta(a|s) / pi_old(a|s) * A ],  A centred and normalised;
2. g = grad L;  direction s = CG(F, -g) with F the Hessian of the mean KL (Fisher) plus damping;
3. full step scaled so that 1/2 s^T F s = max_kl;
4. backtracking line search: accept the first shrunk step that lowers L with KL <= max_kl,
   otherwise roll back to the old parameters.
"""

from __future__ import annotations

import contextlib
from typing import NamedTuple

import torch
from torch.nn.utils import parameters_to_vector, vector_to_parameters

from goalgan_core.config import TRPOConfig
from goalgan_core import exact
from goalgan_core.learner.cg import backtracking_line_search, conjugate_gradient
from goalgan_core.learner.chunked import ChunkedBatch
from goalgan_core.learner.policy import GaussianMLPPolicy, gaussian_kl, gaussian_log_prob
from goalgan_core.threads import one_blas_thread


class TRPOStats(NamedTuple):
    loss_before: float
    loss_after: float
    mean_kl: float
    linesearch_success: bool
    linesearch_steps: int


def flat_grad(output: torch.Tensor, params: list[torch.Tensor], create_graph: bool = False) -> torch.Tensor:
    grads = torch.autograd.grad(output, params, create_graph=create_graph, retain_graph=create_graph)
    return torch.cat([g.reshape(-1) for g in grads])


def gaussian_fisher_product(policy: GaussianMLPPolicy, obs: torch.Tensor, damping: float):
    """F v for the Hessian of the mean KL at the current parameters, in closed form.

    For a Gaussian with state-independent log-std the Hessian at theta_old is
    F = (1/N) J^T diag(1/sigma^2) J for the mean parameters (J = d mean / d theta) and 2 I for the
    log-std, with no cross terms. One forward-mode product (J v) and one backward pass (J^T u)
    replace rllab's double back-propagation of the KL, about 3x faster; a test checks it (and the
    chunked product, ``ChunkedBatch.fisher_product``) against the dense Hessian of the mean KL.
    """
    mean_params = dict(policy.mean_net.named_parameters())
    names, values = list(mean_params), tuple(mean_params.values())
    sizes = [p.numel() for p in values]
    learn_std = policy.log_std.requires_grad
    inv_var = torch.exp(-2 * policy.log_std.detach())
    n = obs.shape[0]

    def mean_of(*ps: torch.Tensor) -> torch.Tensor:
        return torch.func.functional_call(policy.mean_net, dict(zip(names, ps)), (obs,))

    mean = mean_of(*values)

    def product(v: torch.Tensor) -> torch.Tensor:
        parts = list(torch.split(v[: sum(sizes)], sizes))
        tangents = tuple(p.reshape(q.shape) for p, q in zip(parts, values))
        _, jv = torch.func.jvp(mean_of, tuple(p.detach() for p in values), tangents)
        grads = torch.autograd.grad(mean, values, grad_outputs=jv * inv_var / n, retain_graph=True)
        out = [torch.cat([g.reshape(-1) for g in grads])]
        if learn_std:
            out.append(2.0 * v[sum(sizes):])
        return torch.cat(out) + damping * v

    return product


def trpo_update(policy: GaussianMLPPolicy, obs: torch.Tensor, actions: torch.Tensor,
                advantages: torch.Tensor, cfg: TRPOConfig, threads: int = 1) -> TRPOStats:
    """One TRPO step on a batch (obs include the goal); advantages are normalised here.

    ``cfg.chunk_rows`` > 0 runs every pass over the batch in chunks of that many rows on
    ``threads`` threads (``learner.chunked``); 0 runs them on the whole batch at once.
    """
    params = policy.trainable_parameters()
    adv = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    if cfg.chunk_rows > 0:
        return _chunked_update(policy, params, obs, actions, adv, cfg, threads)
    with torch.no_grad():
        old_mean, old_log_std = policy(obs)
        old_logp = policy.log_prob(obs, actions)

    def surrogate() -> torch.Tensor:
        return -(torch.exp(policy.log_prob(obs, actions) - old_logp) * adv).mean()

    loss = surrogate()
    g = flat_grad(loss, params)
    fisher_vector_product = gaussian_fisher_product(policy, obs, cfg.cg_damping)

    def evaluate(x: torch.Tensor) -> tuple[float, float]:
        vector_to_parameters(x, params)
        with torch.no_grad():  # one forward for both: the same operations as surrogate()
            mean, log_std = policy(obs)
            ratio = torch.exp(gaussian_log_prob(actions, mean, log_std) - old_logp)
            return float(-(ratio * adv).mean()), float(gaussian_kl(old_mean, old_log_std, mean, log_std).mean())

    return _trust_region_step(params, float(loss.detach()), g, fisher_vector_product, evaluate, cfg)


def _chunked_update(policy: GaussianMLPPolicy, params: list[torch.Tensor], obs: torch.Tensor,
                    actions: torch.Tensor, adv: torch.Tensor, cfg: TRPOConfig, threads: int) -> TRPOStats:
    """The same step as ``trpo_update`` with the batch's passes chunked and threaded. What runs
    on numpy (``cfg.products``, ``cfg.forward``) runs with its BLAS at one thread, whoever calls:
    OpenBLAS's own threads would make their bits depend on the machine's cores."""
    on_numpy = "numpy" in (cfg.products, cfg.forward)
    with one_blas_thread() if on_numpy else contextlib.nullcontext():
        batch = ChunkedBatch(policy, obs, actions, adv, cfg.chunk_rows, threads, cfg.products, cfg.forward)
        loss, g = batch.loss_and_grad(params)

        def evaluate(x: torch.Tensor) -> tuple[float, float]:
            vector_to_parameters(x, params)
            return batch.loss_and_kl()

        return _trust_region_step(params, loss, g, batch.fisher_product(cfg.cg_damping), evaluate, cfg)


def _trust_region_step(params: list[torch.Tensor], loss: float, g: torch.Tensor, fisher_vector_product,
                       evaluate, cfg: TRPOConfig) -> TRPOStats:
    """Steps 2-4 above: the CG direction, scaled so that 1/2 s^T F s = max_kl, then the line
    search (``evaluate(x)`` sets the parameters to x and returns the surrogate loss and mean KL)."""
    direction = conjugate_gradient(fisher_vector_product, g, iters=cfg.cg_iters)
    shs = direction @ fisher_vector_product(direction)
    step = exact.sqrt(2 * cfg.max_kl / (shs + 1e-8)) * direction  # torch.sqrt's bits depend on the CPU
    x0 = parameters_to_vector(params).detach()
    tried: dict = {}

    def remembered(x: torch.Tensor) -> tuple[float, float]:
        tried["x"], tried["value"] = x, evaluate(x)
        return tried["value"]

    x, ok, n = backtracking_line_search(remembered, x0, step, loss, cfg.max_kl, cfg.backtrack_ratio,
                                        cfg.max_backtracks)
    # an accepted step was the search's last evaluation; a rollback to x0 is evaluated here
    loss_after, kl_after = tried["value"] if tried.get("x") is x else evaluate(x)
    vector_to_parameters(x, params)
    return TRPOStats(loss, loss_after, kl_after, ok, n)
