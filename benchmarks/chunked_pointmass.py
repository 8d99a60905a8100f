"""TRPO's chunked passes on the point-mass tasks against the whole-batch path.

Every task runs TRPO's passes over a batch in 8192-row chunks with the hand-written
Fisher-vector product (``trpo.chunk_rows = 8192``, ``learner.chunked``); the point-mass runs of
the archive were computed with the whole-batch path (``trpo.chunk_rows = 0``: ``torch.func.jvp``
and a backward pass through autograd), the baseline here.

Times outer iterations 1-2 (after iteration 0) of Goal GAN, code profile, quick scale, on the
N-dim point mass (N = 4) and the U-maze, in fresh processes with ``trpo.chunk_rows`` 0 (the
baseline) and 8192, alternating, ``--repeats`` times, at one thread under the numerics pin, and
splits them into TRPO (baseline, GAE, updates) and the rest. The figure is chunked over whole
(medians).

Run: ``python benchmarks/chunked_pointmass.py [--quick] [--repeats N]``; writes
benchmarks/chunked_pointmass.json (not with --quick, which only checks that it runs).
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
import torch
torch.set_num_threads(1)
env, dim, scale, chunk_rows, steps = sys.argv[1], int(sys.argv[2]) or None, sys.argv[3], sys.argv[4], int(sys.argv[5])
exp = Experiment(build_config(env, "goal-gan", seed=0, scale=scale, profile="code", dim=dim,
                              overrides={"trpo.chunk_rows": chunk_rows}))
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

ROUTES = {"whole": "0", "chunked": "8192"}


def one(env: str, dim: int, scale: str, chunk_rows: str, steps: int) -> dict:
    environ = {**os.environ, "GOALGAN_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", CHILD, env, str(dim), scale, chunk_rows, str(steps)], env=environ,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke scale, one repeat: only checks that it runs")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    import goalgan_core  # noqa: F401  (the pin)
    from goalgan_core.numerics import cpu_kind

    scale, repeats, steps = ("smoke", 1, 1) if args.quick else ("quick", args.repeats, 2)
    result = {"what": "seconds per outer iteration (1-2) of Goal GAN, code profile, one thread",
              "cpu": cpu_kind(), "repeats": repeats, "scale": scale, "cases": {}}
    for env, dim in (("point-nd", 4), ("point-maze", 0)):
        runs: dict[str, list[dict]] = {route: [] for route in ROUTES}
        for _ in range(repeats):
            for route, rows in ROUTES.items():
                runs[route].append(one(env, dim, scale, rows, steps))
        case = {route: {"seconds": [round(r["seconds"], 3) for r in rs], "trpo_s": [round(r["trpo_s"], 3) for r in rs]}
                for route, rs in runs.items()}
        med = {route: statistics.median(r["seconds"] for r in rs) for route, rs in runs.items()}
        med_trpo = {route: statistics.median(r["trpo_s"] for r in rs) for route, rs in runs.items()}
        case["chunked_over_whole"] = round(med["chunked"] / med["whole"], 3)
        case["trpo_chunked_over_whole"] = round(med_trpo["chunked"] / med_trpo["whole"], 3)
        name = f"{env}{'-' + str(dim) if dim else ''} {scale}"
        result["cases"][name] = case
        print(f"{name}: whole {case['whole']['seconds']} s (TRPO {case['whole']['trpo_s']}), chunked "
              f"{case['chunked']['seconds']} s (TRPO {case['chunked']['trpo_s']}); chunked / whole "
              f"{case['chunked_over_whole']}x, TRPO {case['trpo_chunked_over_whole']}x", flush=True)
    if not args.quick:
        Path(__file__).with_name("chunked_pointmass.json").write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
