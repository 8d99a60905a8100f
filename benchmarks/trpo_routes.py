"""TRPO's routes (``config.ROUTE_KEYS``): an outer iteration on each, the same mathematics.

* ``whole``: ``trpo.chunk_rows = 0``, every pass on the whole batch through autograd
  (``torch.func.jvp`` and a backward pass); the point-mass runs of the archive used it.
* ``chunked-torch``: 8192-row chunks with the hand-written Fisher-vector product, its matrix
  products on torch (MKL; under the pin its ``COMPATIBLE`` branch); the Ant runs of the archive.
* ``chunked-numpy``: the same on numpy's OpenBLAS (``trpo.products = 'numpy'``), the other passes
  (old values, the surrogate's gradient, the line search) still on torch (``trpo.forward = 'torch'``);
* ``chunked-numpy-forward``: those passes on numpy too (``trpo.forward = 'numpy'``), the default.

Times outer iterations 1-2 (after iteration 0; the Ant Maze: iteration 1) of Goal GAN, code
profile, quick scale, on the N-dim point mass (N = 4), the U-maze and the Ant Maze (no whole-batch
row: its profile never used it), in fresh processes, the routes alternating, ``--repeats`` times,
at one thread under the numerics pin, split into TRPO (baseline, GAE, updates) and the rest. The
baseline of each ratio is the route the archive's runs of that task used, in the same run.

Run: ``python benchmarks/trpo_routes.py [--quick] [--repeats N]``; writes benchmarks/trpo_routes.json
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
from goalgan_core.experiment import Experiment
from goalgan_core.profiles import build_config
from goalgan_core.threads import pin_blas
import torch
pin_blas(); torch.set_num_threads(1)  # as in a run at one thread
env, dim, scale, route, steps = sys.argv[1], int(sys.argv[2]) or None, sys.argv[3], json.loads(sys.argv[4]), int(sys.argv[5])
exp = Experiment(build_config(env, "goal-gan", seed=0, scale=scale, profile="code", dim=dim, overrides=route))
exp.start()
trpo = 0.0
update = exp.policy_update
def timed(*a, **k):
    global trpo
    t = time.perf_counter()
    try:
        return update(*a, **k)
    finally:
        trpo += time.perf_counter() - t
exp.policy_update = timed
t = time.perf_counter()
for _ in range(steps):
    exp.step()
seconds = time.perf_counter() - t
from goalgan_core import numerics
print(json.dumps({"seconds": seconds / steps, "trpo_s": trpo / steps, "numerics": numerics.settings()["observed"]}))
"""

ROUTES = {"whole": {"trpo.chunk_rows": "0"},
          "chunked-torch": {"trpo.chunk_rows": "8192", "trpo.products": "torch", "trpo.forward": "torch"},
          "chunked-numpy": {"trpo.chunk_rows": "8192", "trpo.products": "numpy", "trpo.forward": "torch"},
          "chunked-numpy-forward": {"trpo.chunk_rows": "8192", "trpo.products": "numpy", "trpo.forward": "numpy"}}

CASES = (("point-nd", 4, ("whole", "chunked-torch", "chunked-numpy", "chunked-numpy-forward")),
         ("point-maze", 0, ("whole", "chunked-torch", "chunked-numpy", "chunked-numpy-forward")),
         ("ant-maze", 0, ("chunked-torch", "chunked-numpy", "chunked-numpy-forward")))
"""(task, N-dim dimension or 0, routes; the first is the baseline: the archive's route there)."""


def one(env: str, dim: int, scale: str, route: dict, steps: int) -> dict:
    environ = {**os.environ, "GOALGAN_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", CHILD, env, str(dim), scale, json.dumps(route), str(steps)], env=environ,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke scale, one repeat: only checks that it runs")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    import goalgan_core  # noqa: F401  (the pin)
    from goalgan_core.numerics import cpu_kind

    scale, repeats = ("smoke", 1) if args.quick else ("quick", args.repeats)
    result = {"what": "seconds per outer iteration of Goal GAN, code profile, one thread, pinned numerics",
              "cpu": cpu_kind(), "repeats": repeats, "scale": scale, "cases": {}}
    for env, dim, routes in CASES:
        steps = 1 if args.quick or env == "ant-maze" else 2
        runs: dict[str, list[dict]] = {route: [] for route in routes}
        for _ in range(repeats):
            for route in routes:
                runs[route].append(one(env, dim, scale, ROUTES[route], steps))
        case = {route: {"seconds": [round(r["seconds"], 3) for r in rs], "trpo_s": [round(r["trpo_s"], 3) for r in rs]}
                for route, rs in runs.items()}
        med = {route: statistics.median(r["seconds"] for r in rs) for route, rs in runs.items()}
        med_trpo = {route: statistics.median(r["trpo_s"] for r in rs) for route, rs in runs.items()}
        base = routes[0]
        case["over_" + base] = {route: round(med[route] / med[base], 3) for route in routes[1:]}
        case["trpo_over_" + base] = {route: round(med_trpo[route] / med_trpo[base], 3) for route in routes[1:]}
        name = f"{env}{'-' + str(dim) if dim else ''} {scale}"
        result["cases"][name] = case
        print(f"{name} ({steps} iteration(s) a run):", flush=True)
        for route in routes:
            ratio = "" if route == base else (f"; {case['over_' + base][route]}x {base}, TRPO "
                                              f"{case['trpo_over_' + base][route]}x")
            print(f"  {route:21s} {case[route]['seconds']} s (TRPO {case[route]['trpo_s']}){ratio}", flush=True)
    if not args.quick:
        Path(__file__).with_name("trpo_routes.json").write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
