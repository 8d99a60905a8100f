"""TRPO's passes over a batch in fixed row chunks on a thread pool, with a hand-written
Fisher-vector product.

Why: on the Ant's 100 000-step batches the conjugate-gradient Fisher-vector products were the
largest cost of an outer iteration after the physics, and torch ran them on one core. Here

* the batch is split into chunks of ``chunk_rows`` rows; each chunk is computed on one thread
  and the partial sums are added in chunk order, so the result does not depend on how many
  threads there are (a test checks);
* the Fisher-vector product of the tanh MLP's mean is written out: the forward activations at
  the update's starting parameters are computed once, then each product is one forward-mode pass
  (J v) and one backward pass (J^T u) of plain matrix products, with nothing recorded for
  autograd. For a state-independent Gaussian, F = (1/N) J^T diag(1/sigma^2) J for the mean
  parameters and 2 I for the log-std (the Hessian of the mean KL at the old parameters; tests
  compare it with the dense Hessian of the mean KL).

* the products of that Fisher-vector product can run on numpy's OpenBLAS (``trpo.products =
  'numpy'``, the default), which under the numerics pin is about twice as fast on these skinny
  products as torch's MKL in its reproducible branch (``benchmarks/blas_products.py``);
* the other passes (the old policy's values and the activations the product reuses, the
  surrogate's gradient, the line search) can run on numpy too (``trpo.forward = 'numpy'``, the
  default). The surrogate's gradient is taken where TRPO takes it, at the batch's own parameters,
  where the likelihood ratio is 1: d loss / d mean = -(A / N) (a - mu) / sigma^2 goes back
  through the same J^T pass as the Fisher-vector product's, and the log-std's part is
  -(1/N) sum A ((a - mu)^2 / sigma^2 - 1).

Each choice is a back end in a table: ``PASSES[trpo.forward]`` (``TorchPasses``, ``NumpyPasses``)
and ``PRODUCTS[trpo.products]`` (``torch_products``, ``numpy_products``). The torch back ends stay
for the stored runs that took them (``goalgan reproduce`` recomputes a run on its recorded route)
and as the baseline of ``benchmarks/trpo_routes.py`` and ``benchmarks/blas_products.py``.

The numbers differ from the whole-batch path (``trpo.chunk_rows = 0``) and between the routes in
the last bits of float32 sums, so a run records which route it used (``config.ROUTE_KEYS``).
Each forward pass is computed once: the batch's old values and the product's activations come
from one pass, and the line search's surrogate and KL from one pass per step.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from typing import Callable

import numpy as np
import torch
from torch import nn

from goalgan_core.learner.policy import GaussianMLPPolicy, gaussian_kl, gaussian_log_prob

_POOLS: dict[int, ThreadPoolExecutor] = {}


def thread_pool(threads: int) -> ThreadPoolExecutor:
    """One pool per thread count and process (torch releases the GIL inside its kernels)."""
    if threads not in _POOLS:
        _POOLS[threads] = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="goalgan-trpo")
    return _POOLS[threads]


class ChunkedBatch:
    """A TRPO batch (inputs, actions, normalised advantages) split into fixed row chunks; its
    passes run on one back end (``PASSES[forward]``) and its Fisher-vector product's matrix
    products on another (``PRODUCTS[products]``)."""

    def __init__(self, policy: GaussianMLPPolicy, obs: torch.Tensor, actions: torch.Tensor,
                 advantages: torch.Tensor, chunk_rows: int, threads: int, products: str = "torch",
                 forward: str = "torch") -> None:
        for name, value, table in (("products", products, PRODUCTS), ("forward", forward, PASSES)):
            if value not in table:
                raise ValueError(f"{name} must be one of {', '.join(map(repr, table))}, got {value!r}")
        self.policy, self.n = policy, obs.shape[0]
        self.pool = thread_pool(max(1, threads))
        self.obs = torch.split(obs, chunk_rows)
        self.actions = torch.split(actions, chunk_rows)
        self.adv = torch.split(advantages, chunk_rows)
        self.linears = [m for m in policy.mean_net if isinstance(m, nn.Linear)]
        hidden = [m for m in policy.mean_net if not isinstance(m, nn.Linear)]
        if not all(isinstance(m, nn.Tanh) for m in hidden) or len(hidden) != len(self.linears) - 1:
            raise ValueError("the chunked Fisher-vector product needs a tanh MLP (Linear, Tanh, ..., Linear)")

        self.weights = [m.weight.detach() for m in self.linears]
        self.biases = [m.bias.detach() for m in self.linears]
        self.passes = PASSES[forward](self)
        self.products = PRODUCTS[products]
        self.cache, self.old_mean, self.old_log_std, self.old_logp = (list(x) for x in zip(*self.map(self.passes.old)))

    def map(self, fn: Callable[[int], object]) -> list:
        """fn(chunk index) for every chunk, on the pool; results in chunk order."""
        return list(self.pool.map(fn, range(len(self.obs))))

    # ------------------------------------------------------------------ TRPO's quantities
    def loss_and_grad(self, params: list[torch.Tensor]) -> tuple[float, torch.Tensor]:
        """Surrogate loss -mean(ratio * A) and its gradient (``TorchPasses`` at the current
        parameters, ``NumpyPasses`` at the batch's own, where TRPO takes it)."""
        return self.passes.loss_and_grad(params)

    def loss_and_kl(self) -> tuple[float, float]:
        """Surrogate loss and mean KL(old || current) without gradients (the line search)."""
        return self.passes.loss_and_kl()

    def fisher_product(self, damping: float) -> Callable[[torch.Tensor], torch.Tensor]:
        """F v at the old parameters, those the batch was built at: the closed form of the module
        docstring, on the activations computed then."""
        shapes = [(w.shape, b.shape) for w, b in zip(self.weights, self.biases)]
        sizes = [n for w, b in shapes for n in (w.numel(), b.numel())]
        fisher = _Fisher(shapes, sizes, sum(sizes), self.policy.log_std.requires_grad,
                         torch.exp(-2 * self.policy.log_std.detach()) / self.n, damping)
        return self.products(self, fisher)


class _Fisher:
    """What both products need: the parameters' shapes and flat sizes, whether the log-std is
    learned, diag(1/sigma^2) / N, and the damping."""

    def __init__(self, shapes: list, sizes: list[int], n_mean: int, learn_std: bool, scale: torch.Tensor,
                 damping: float) -> None:
        self.shapes, self.sizes, self.n_mean, self.learn_std = shapes, sizes, n_mean, learn_std
        self.scale, self.damping = scale, damping


# ---------------------------------------------------------------------- the passes' back ends
class TorchPasses:
    """The batch's passes on torch (``trpo.forward = 'torch'``): the old policy's values and the
    activations the product reuses from one pass, the surrogate's gradient by autograd at the
    current parameters, the line search's surrogate and KL from one forward per step."""

    def __init__(self, batch: ChunkedBatch) -> None:
        self.batch = batch

    def activations(self, i: int) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
        """Chunk i's inputs and hidden activations at the old parameters, and tanh's slopes
        there: what the Fisher-vector product reuses. The same operations as ``mean_net``
        (``nn.Linear`` is ``addmm`` on 2-D inputs), so the same bits."""
        b = self.batch
        h, hs, slopes = b.obs[i], [b.obs[i]], []
        for w, bias in zip(b.weights[:-1], b.biases[:-1]):
            h = torch.tanh(torch.addmm(bias, h, w.T))
            hs.append(h)
            slopes.append(1 - h * h)
        return hs, slopes

    def old(self, i: int) -> tuple:
        b = self.batch
        with torch.no_grad():
            hs, slopes = self.activations(i)
            mean = torch.addmm(b.biases[-1], hs[-1], b.weights[-1].T)  # = the last nn.Linear
            log_std = b.policy.log_std.expand_as(mean)
            return (hs, slopes), mean, log_std, gaussian_log_prob(b.actions[i], mean, log_std)

    def loss_and_grad(self, params: list[torch.Tensor]) -> tuple[float, torch.Tensor]:
        b = self.batch

        def part(i: int) -> tuple[torch.Tensor, torch.Tensor]:
            ratio = torch.exp(b.policy.log_prob(b.obs[i], b.actions[i]) - b.old_logp[i])
            loss = -(ratio * b.adv[i]).sum() / b.n
            grads = torch.autograd.grad(loss, params)
            return loss.detach(), torch.cat([g.reshape(-1) for g in grads])

        loss, grad = _in_chunk_order(b.map(part))
        return float(loss), grad

    def loss_and_kl(self) -> tuple[float, float]:
        b = self.batch

        def part(i: int) -> tuple[torch.Tensor, torch.Tensor]:
            with torch.no_grad():  # grad mode is per thread: set it in the worker
                mean, log_std = b.policy(b.obs[i])  # one forward for both sums
                ratio = torch.exp(gaussian_log_prob(b.actions[i], mean, log_std) - b.old_logp[i])
                kl = gaussian_kl(b.old_mean[i], b.old_log_std[i], mean, log_std)
                return -(ratio * b.adv[i]).sum(), kl.sum()

        loss, kl = _in_chunk_order(b.map(part))
        return float(loss) / b.n, float(kl) / b.n

    @staticmethod
    def torch_cache(cache: list) -> list:
        return cache


class NumpyPasses:
    """The batch's passes on numpy float32 (``trpo.forward = 'numpy'``, the default): the same
    passes as ``TorchPasses``, the surrogate's gradient in closed form at the batch's own
    parameters (module docstring)."""

    def __init__(self, batch: ChunkedBatch) -> None:
        self.batch = batch
        self.obs, self.actions, self.adv = ([x.numpy() for x in xs] for xs in (batch.obs, batch.actions, batch.adv))
        self.old_ws, self.old_bs = [w.numpy() for w in batch.weights], [b.numpy() for b in batch.biases]
        self.old_log_std = batch.policy.log_std.detach().numpy().copy()  # the old one, whatever the step does

    def forward(self, i: int, ws: list[np.ndarray], bs: list[np.ndarray],
                keep: bool) -> tuple[np.ndarray, tuple[list[np.ndarray], list[np.ndarray]]]:
        """Chunk i through the tanh MLP at weights ws and biases bs: the mean, and (keep) the
        inputs, hidden activations and tanh's slopes that the J^T passes reuse."""
        h = self.obs[i]
        hs, slopes = [h], []
        for w, b in zip(ws[:-1], bs[:-1]):
            z = h @ w.T
            z += b
            h = np.tanh(z, out=z)
            if keep:
                hs.append(h)
                slopes.append(1 - h * h)
        mean = h @ ws[-1].T
        mean += bs[-1]
        return mean, (hs, slopes)

    def old(self, i: int) -> tuple:
        mean, cache = self.forward(i, self.old_ws, self.old_bs, keep=True)
        return cache, mean, self.old_log_std, _np_log_prob(self.actions[i], mean, self.old_log_std)

    def loss_and_grad(self, params: list[torch.Tensor]) -> tuple[float, torch.Tensor]:
        """At the batch's parameters: ratio 1, the gradient in the mean through J^T, the
        log-std's in closed form (``params`` are those parameters)."""
        b = self.batch
        ws = [w.numpy() for w in b.weights]
        log_std = b.policy.log_std.detach().numpy()
        inv_std = np.exp(-log_std)
        learn_std = b.policy.log_std.requires_grad

        def part(i: int) -> list[np.ndarray]:
            hs, slopes = b.cache[i]
            z = (self.actions[i] - b.old_mean[i]) * inv_std
            weight = self.adv[i][:, None] / -b.n  # -(A / N)
            out = [-self.adv[i].sum() / b.n, *_backward(weight * z * inv_std, hs, slopes, ws)]
            return out + [(weight * (z * z - 1)).sum(0)] if learn_std else out

        loss, *grads = _in_chunk_order(b.map(part))
        return float(loss), torch.from_numpy(np.concatenate([g.reshape(-1) for g in grads]))

    def loss_and_kl(self) -> tuple[float, float]:
        b = self.batch
        ws = [m.weight.detach().numpy() for m in b.linears]
        bs = [m.bias.detach().numpy() for m in b.linears]
        log_std = b.policy.log_std.detach().numpy()

        def part(i: int) -> tuple[np.ndarray, np.ndarray]:
            mean, _ = self.forward(i, ws, bs, keep=False)  # one forward for both sums
            ratio = np.exp(_np_log_prob(self.actions[i], mean, log_std) - b.old_logp[i])
            kl = _np_kl(b.old_mean[i], b.old_log_std[i], mean, log_std)
            return -(ratio * self.adv[i]).sum(), kl.sum()

        loss, kl = _in_chunk_order(b.map(part))
        return float(loss) / b.n, float(kl) / b.n

    @staticmethod
    def torch_cache(cache: list) -> list:
        """Torch views of numpy's activations, for torch's products."""
        return [([torch.from_numpy(h) for h in hs], [torch.from_numpy(d) for d in slopes]) for hs, slopes in cache]


PASSES: dict[str, type] = {"torch": TorchPasses, "numpy": NumpyPasses}
"""``trpo.forward`` -> the back end of the batch's passes."""


# ---------------------------------------------------------------------- the products' back ends
def torch_products(batch: ChunkedBatch, f: _Fisher) -> Callable[[torch.Tensor], torch.Tensor]:
    """``fisher_product`` with its matrix products on torch (``trpo.products = 'torch'``)."""
    weights, cache = batch.weights, batch.passes.torch_cache(batch.cache)

    def chunk_product(i: int, tangents: list[tuple[torch.Tensor, torch.Tensor]]) -> list[torch.Tensor]:
        hs, slopes = cache[i]
        with torch.no_grad():
            jv = None  # forward mode: d mean = J v, layer by layer
            for layer, (dw, db) in enumerate(tangents):
                z = torch.addmm(db, hs[layer], dw.T)
                if jv is not None:
                    z.addmm_(jv, weights[layer].T)
                jv = z * slopes[layer] if layer < len(slopes) else z
            g = jv * f.scale  # diag(1/sigma^2) / N
            out = []
            for layer in reversed(range(len(weights))):  # backward: J^T g
                out += [g.sum(0), (g.T @ hs[layer]).reshape(-1)]
                if layer > 0:
                    g = (g @ weights[layer]) * slopes[layer - 1]
        return out[::-1]

    def product(v: torch.Tensor) -> torch.Tensor:
        parts = torch.split(v[:f.n_mean], f.sizes)
        tangents = [(parts[2 * k].reshape(w), parts[2 * k + 1].reshape(b)) for k, (w, b) in enumerate(f.shapes)]
        total = _in_chunk_order(batch.map(lambda i: chunk_product(i, tangents)))
        return _with_log_std(torch.cat(total), v, f.n_mean, f.learn_std, f.damping)

    return product


def numpy_products(batch: ChunkedBatch, f: _Fisher) -> Callable[[torch.Tensor], torch.Tensor]:
    """``fisher_product`` with its matrix products on numpy's BLAS (``trpo.products = 'numpy'``,
    the default): the same passes over the same activations (views, not copies), the products
    through OpenBLAS at one thread (``threads.one_blas_thread`` holds it there while a run runs),
    the partial sums added in chunk order."""
    ws = [w.numpy() for w in batch.weights]
    acts = [([_numpy(h) for h in hs], [_numpy(d) for d in slopes]) for hs, slopes in batch.cache]
    inv_var = f.scale.numpy()

    def chunk_product(i: int, tangents: list[tuple[np.ndarray, np.ndarray]]) -> list[np.ndarray]:
        hs, slopes = acts[i]
        jv = None  # forward mode: d mean = J v, layer by layer
        for layer, (dw, db) in enumerate(tangents):
            z = hs[layer] @ dw.T
            z += db
            if jv is not None:
                z += jv @ ws[layer].T
            jv = z * slopes[layer] if layer < len(slopes) else z
        return _backward(jv * inv_var, hs, slopes, ws)  # diag(1/sigma^2) / N, then J^T

    def product(v: torch.Tensor) -> torch.Tensor:
        parts = np.split(v[:f.n_mean].detach().numpy(), np.cumsum(f.sizes)[:-1])
        tangents = [(parts[2 * k].reshape(tuple(w)), parts[2 * k + 1].reshape(tuple(b)))
                    for k, (w, b) in enumerate(f.shapes)]
        total = _in_chunk_order(batch.map(lambda i: chunk_product(i, tangents)))
        return _with_log_std(torch.from_numpy(np.concatenate(total)), v, f.n_mean, f.learn_std, f.damping)

    return product


PRODUCTS: dict[str, Callable[[ChunkedBatch, _Fisher], Callable[[torch.Tensor], torch.Tensor]]] = {
    "torch": torch_products, "numpy": numpy_products}
"""``trpo.products`` -> the back end of the Fisher-vector product's matrix products."""


def _in_chunk_order(per_chunk: list[list]) -> list:
    """The chunks' partial products added in chunk order, so that the sum does not depend on
    how many threads computed them."""
    total = per_chunk[0]
    for other in per_chunk[1:]:
        total = [a + b for a, b in zip(total, other)]
    return total


def _with_log_std(mean_part: torch.Tensor, v: torch.Tensor, n_mean: int, learn_std: bool,
                  damping: float) -> torch.Tensor:
    """F v from its mean parameters' part: the log-std's block is 2 I; plus the damping."""
    pieces = [mean_part, 2.0 * v[n_mean:]] if learn_std else [mean_part]
    return torch.cat(pieces) + damping * v


def _backward(g: np.ndarray, hs: list[np.ndarray], slopes: list[np.ndarray], ws: list[np.ndarray]) -> list[np.ndarray]:
    """J^T g for one chunk (g: a derivative in the mean per row): each layer's weight and bias
    parts, in the parameters' order (W_1, b_1, ..., W_L, b_L)."""
    out = []
    for layer in reversed(range(len(ws))):
        out += [g.sum(0), (g.T @ hs[layer]).reshape(-1)]
        if layer > 0:
            g = (g @ ws[layer]) * slopes[layer - 1]
    return out[::-1]


def _numpy(x) -> np.ndarray:
    return x if isinstance(x, np.ndarray) else x.numpy()


def _np_log_prob(actions: np.ndarray, mean: np.ndarray, log_std: np.ndarray) -> np.ndarray:
    """``policy.gaussian_log_prob`` in numpy float32."""
    z = (actions - mean) / np.exp(log_std)
    return (-0.5 * z * z - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)


def _np_kl(mean0: np.ndarray, log_std0: np.ndarray, mean1: np.ndarray, log_std1: np.ndarray) -> np.ndarray:
    """``policy.gaussian_kl`` in numpy float32: KL(N0 || N1) per row."""
    var0, var1 = np.exp(2 * log_std0), np.exp(2 * log_std1)
    return (log_std1 - log_std0 + (var0 + (mean0 - mean1) ** 2) / (2 * var1) - 0.5).sum(-1)
