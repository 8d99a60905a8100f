"""What the numerics pin costs: an outer iteration pinned against the machine's own kernels.

Times outer iteration 1 (after iteration 0) of Goal GAN, code profile, on the point-mass U-maze
(quick scale) and on the Ant Maze (quick scale: TRPO batches of 20 000 steps; ``--ant-scale
paper`` for the 100 000-step batches), each in a fresh process with ``GOALGAN_NUMERICS=pinned``
and ``native``, alternating, ``--repeats`` times, at one thread (as the queue runs). The
baseline is ``native`` measured in the same run; the figure is the ratio of the medians.

Run: ``python benchmarks/numerics.py [--quick] [--repeats N] [--ant-scale quick|paper]``; writes
benchmarks/numerics.json (``--ant-scale paper``: numerics_ant_paper.json; not with --quick, which
only checks that it runs). Each iteration is split into TRPO (baseline,
GAE, updates), labels and GAN, and the rest (rollouts: training and coverage).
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
pin_blas(); torch.set_num_threads(1)
env, scale, overrides = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
exp = Experiment(build_config(env, "goal-gan", seed=0, scale=scale, profile="code", overrides=overrides))
exp.start()
phases = {"trpo": 0.0, "gan": 0.0}
def timed(name, fn):
    def wrapper(*a, **k):
        t = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            phases[name] += time.perf_counter() - t
    return wrapper
exp.policy_update = timed("trpo", exp.policy_update)
exp.label = timed("gan", exp.label)
exp.generator.update = timed("gan", exp.generator.update)
t = time.perf_counter(); row = exp.step(); seconds = time.perf_counter() - t
phases["rollouts and rest"] = seconds - phases["trpo"] - phases["gan"]
from goalgan_core import numerics
print(json.dumps({"seconds": seconds, "phases": phases, "env_steps": int(row["env_steps"]),
                  "numerics": numerics.settings()}))
"""


def one(env: str, scale: str, mode: str, overrides: dict) -> dict:
    environ = {**os.environ, "GOALGAN_NUMERICS": mode, "GOALGAN_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", CHILD, env, scale, json.dumps(overrides)], env=environ,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke scale, one repeat: only checks that it runs")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--ant-scale", default="quick", choices=("quick", "paper"))
    args = parser.parse_args()
    cases = [("point-maze", "smoke" if args.quick else "quick", {}),
             ("ant-maze", "smoke" if args.quick else args.ant_scale, {})]
    repeats = 1 if args.quick else args.repeats
    result = {"machine": None, "repeats": repeats, "cases": {}}
    for env, scale, overrides in cases:
        seconds: dict[str, list[float]] = {"pinned": [], "native": []}
        phases: dict[str, list[dict]] = {"pinned": [], "native": []}
        for _ in range(repeats):
            for mode in ("pinned", "native"):
                out = one(env, scale, mode, overrides)
                seconds[mode].append(out["seconds"])
                phases[mode].append(out["phases"])
        ratio = statistics.median(seconds["pinned"]) / statistics.median(seconds["native"])
        split = {mode: {k: statistics.median(p[k] for p in phases[mode]) for k in phases[mode][0]} for mode in phases}
        result["cases"][f"{env} {scale}"] = {**seconds, "phases_median_s": split, "pinned_over_native": ratio}
        print(f"{env} {scale}: pinned {min(seconds['pinned']):.2f}-{max(seconds['pinned']):.2f} s, native "
              f"{min(seconds['native']):.2f}-{max(seconds['native']):.2f} s; median ratio {ratio:.3f}", flush=True)
        for name in split["pinned"]:
            print(f"  {name:18s} pinned {split['pinned'][name]:6.2f} s  native {split['native'][name]:6.2f} s")
    from goalgan_core.numerics import cpu_kind  # after the children: importing the package pins this process

    result["machine"] = cpu_kind()
    if not args.quick:
        name = "numerics.json" if args.ant_scale == "quick" else f"numerics_ant_{args.ant_scale}.json"
        Path(__file__).with_name(name).write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
