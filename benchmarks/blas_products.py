"""TRPO's matrix products under the numerics pin: torch's MKL against numpy's OpenBLAS.

Under the pin (docs/performance.md, *What the numerics pin costs*) torch's float32 products run in
MKL's ``COMPATIBLE`` branch, which is what makes a pinned Ant iteration's TRPO cost more than a
native one; numpy's OpenBLAS is pinned to its ``Haswell`` kernels, which run at full speed on
every x86-64-v3 CPU. This times the products of one Fisher-vector product of the Ant policy
(``ChunkedBatch.fisher_product``: per 8192-row chunk, the forward-mode pass ``h W^T`` and the
backward pass ``g^T h`` and ``g W`` through each layer) over a paper-budget batch of 100 000 rows,
once through torch and once through numpy, in fresh processes with ``GOALGAN_NUMERICS=pinned``
and ``native``, alternating, ``--repeats`` times, at one thread. The baseline is torch in the same
process; the figure is numpy's time over torch's (medians). It also checks that numpy's products
give the same bits at one and at two OpenBLAS threads (GEMM splits rows and columns among its
threads, not the sums), which a route of TRPO through OpenBLAS would need.

Run: ``python benchmarks/blas_products.py [--repeats N] [--quick]``; writes benchmarks/blas_products.json
(not with --quick, which only checks that it runs).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

CHILD = """
import goalgan_core, json, sys, time
import numpy as np, torch
from threadpoolctl import threadpool_limits
from goalgan_core import numerics
from goalgan_core.profiles import build_config
torch.set_num_threads(1)
cfg = build_config("ant-maze", "goal-gan", seed=0, scale="paper", profile="code")
rows, chunk = int(sys.argv[3]) or cfg.trpo.batch_size, cfg.trpo.chunk_rows
widths = [int(sys.argv[1]), *cfg.policy.hidden_sizes, int(sys.argv[2])]
rng = np.random.default_rng(0)
weights = [(rng.standard_normal((o, i)) / np.sqrt(i)).astype(np.float32) for i, o in zip(widths, widths[1:])]
chunks = [rng.standard_normal((min(chunk, rows - s), widths[0])).astype(np.float32) for s in range(0, rows, chunk)]

def fvp_products(mm, ws, xs):
    for x in xs:
        hs, h = [x], x
        for w in ws[:-1]:
            h = mm(h, w.T)
            hs.append(h)
        jv = None
        for layer, w in enumerate(ws):  # forward mode: the tangent's product and the running one
            z = mm(hs[layer], w.T)
            jv = z if jv is None else z + mm(jv, w.T)
        g = jv
        for layer in reversed(range(len(ws))):  # backward: J^T g
            mm(g.T, hs[layer])
            if layer > 0:
                g = mm(g, ws[layer])
    return g

def timed(fn):
    t = time.perf_counter(); fn(); return time.perf_counter() - t

tw = [torch.from_numpy(w) for w in weights]
tx = [torch.from_numpy(x) for x in chunks]
with threadpool_limits(1):
    fvp_products(np.matmul, weights, chunks[:2]); fvp_products(torch.mm, tw, tx[:2])  # warm up
    out = {"torch_s": timed(lambda: fvp_products(torch.mm, tw, tx)),
           "numpy_s": timed(lambda: fvp_products(np.matmul, weights, chunks))}
    one = fvp_products(np.matmul, weights, chunks[:1])
with threadpool_limits(2):
    two = fvp_products(np.matmul, weights, chunks[:1])
out["numpy_same_bits_at_1_and_2_threads"] = bool(np.array_equal(one, two))
out["rows"], out["widths"], out["numerics"] = rows, widths, numerics.settings()
print(json.dumps(out))
"""


def one(mode: str, obs_dim: int, action_dim: int, rows: int) -> dict:
    """One fresh process under ``mode``; ``rows`` 0 is the paper's batch."""
    environ = {**os.environ, "GOALGAN_NUMERICS": mode, "GOALGAN_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", CHILD, str(obs_dim), str(action_dim), str(rows)], env=environ,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="one repeat over 2 chunks: only checks that it runs")
    args = parser.parse_args()
    repeats, rows = (1, 16384) if args.quick else (args.repeats, 0)
    import goalgan_core  # noqa: F401  (the pin, before numpy)
    from goalgan_core.numerics import cpu_kind
    from goalgan_core.profiles import build_config
    from goalgan_core.tasks import make_task

    cfg = build_config("ant-maze", "goal-gan", seed=0, scale="paper", profile="code")
    task = make_task(cfg.env, cfg.eval)
    import numpy as np

    obs_dim = task.observation_input(np.zeros((1, task.obs_dim)), np.zeros((1, task.goal_dim))).shape[1]
    action_dim = task.action_dim
    runs: dict[str, list[dict]] = {"pinned": [], "native": []}
    for _ in range(repeats):
        for mode in runs:
            runs[mode].append(one(mode, obs_dim, action_dim, rows))
    summary = {}
    for mode, rs in runs.items():
        t, n = statistics.median(r["torch_s"] for r in rs), statistics.median(r["numpy_s"] for r in rs)
        summary[mode] = {"torch_s": [round(r["torch_s"], 3) for r in rs], "numpy_s": [round(r["numpy_s"], 3) for r in rs],
                         "numpy_over_torch": round(n / t, 3),
                         "numpy_same_bits_at_1_and_2_threads": all(r["numpy_same_bits_at_1_and_2_threads"] for r in rs),
                         "numerics": rs[0]["numerics"]["observed"]}
        print(f"{mode}: torch {summary[mode]['torch_s']} s, numpy {summary[mode]['numpy_s']} s, "
              f"numpy / torch {summary[mode]['numpy_over_torch']}x")
    result = {"what": "the matrix products of one Fisher-vector product of the Ant policy over a paper-budget "
                      "batch, one thread", "rows": runs["pinned"][0]["rows"], "widths": runs["pinned"][0]["widths"],
              "repeats": repeats, "cpu": cpu_kind(), **summary}
    if args.quick:
        return
    Path(__file__).with_name("blas_products.json").write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
