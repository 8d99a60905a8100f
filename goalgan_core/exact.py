"""Square roots whose bits do not depend on the CPU, and the RMSProp that uses them.

torch's ``sqrt`` (and ``pow(x, 0.5)``) of a CPU tensor is not the correctly rounded square root
for about 15% of float32 inputs, and which bits it returns depends on the CPU it runs on, under
the numerics pin too (the pin fixes torch's vectorised kernels at AVX2, but not this). Measured
with torch 2.13.0 on 100 000 uniform float32 values in [0, 10): 15 385 differ from numpy's
``sqrt`` on an Intel Xeon with AVX-512, 14 408 under QEMU emulating an AMD EPYC (Rome), and the
two sets differ; tanh, exp, log, sums and matrix products gave the same bits on both. This is
what made the pinned reference runs part between an AMD EPYC and an Intel Xeon at outer
iteration 1 (docs/figures.md).

numpy's ``sqrt`` is IEEE 754's correctly rounded square root, the same bits on every CPU. The
computing path takes its square roots here: TRPO's step scale and RMSProp's denominator (the
Goal GAN's optimisers). Neither needs a gradient through the root.
"""

from __future__ import annotations

import numpy as np
import torch


def sqrt(t: torch.Tensor) -> torch.Tensor:
    """The correctly rounded square root of a CPU tensor (same dtype and shape; no gradient)."""
    return torch.as_tensor(np.sqrt(t.detach().numpy()))


class RMSprop(torch.optim.RMSprop):
    """torch's RMSprop step (no momentum, not centred, no weight decay) with ``sqrt`` above.

    The same update, state and state dict as ``torch.optim.RMSprop`` (a test holds it equal to
    torch's with torch's square root put back), so optimiser states load either way."""

    @torch.no_grad()
    def step(self, closure=None):  # noqa: ARG002 - torch's signature; no closure is used
        for group in self.param_groups:
            lr, alpha, eps = group["lr"], group["alpha"], group["eps"]
            for param in group["params"]:
                if param.grad is None:
                    continue
                state = self.state[param]
                if not state:
                    state["step"] = torch.tensor(0.0)
                    state["square_avg"] = torch.zeros_like(param, memory_format=torch.preserve_format)
                state["step"] += 1
                square_avg = state["square_avg"]
                square_avg.mul_(alpha).addcmul_(param.grad, param.grad, value=1 - alpha)
                param.addcdiv_(param.grad, sqrt(square_avg).add_(eps), value=-lr)
        return None
