"""The numerics pin (goalgan_core.numerics) and the reference runs that prove it across CPU kinds."""

import json
import os
import subprocess
import sys

import pytest

from goalgan_core import numerics
from goalgan_core.config import TRPOConfig
from goalgan_core.results import RunStore
from goalgan_core.study.figures import repo_root
from goalgan_core.study.reproduce import reference_runs, reproduce


def _python(code: str, **env) -> subprocess.CompletedProcess:
    clean = {k: v for k, v in os.environ.items() if k not in numerics.pin_values() and k != numerics.MODE_VAR}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={**clean, **env},
                          cwd=repo_root(), timeout=300)


def test_this_process_computes_with_the_pinned_kernels():
    """conftest imports goalgan_core first, as every entry point does: the libraries report the
    pin's kernels, read back from each (OpenBLAS via threadpoolctl, MKL via mkl_cbwr_get)."""
    if numerics.unsupported_reason() or os.environ.get("OPENBLAS_CORETYPE", "Haswell") != "Haswell":
        pytest.skip("the pin is not in force on this machine (docs/performance.md)")
    assert numerics.observed() == {"openblas_core": "Haswell", "numpy_avx512": "false",
                                   "torch_cpu_capability": "avx2", "mkl_branch": "COMPATIBLE"}
    assert numerics.problems() == []


def test_libraries_loaded_before_goalgan_core_with_other_kernels_stop_a_run_with_one_line():
    result = _python("import torch; torch.ones(2).tanh(); import goalgan_core, goalgan_core.numerics as n; n.check()",
                     ATEN_CPU_CAPABILITY="default")
    err = result.stderr.strip().splitlines()[-1]
    assert result.returncode != 0 and "numerics pin did not take effect" in err
    assert "torch_cpu_capability is default (pin: avx2)" in err and "import goalgan_core first" in err


def test_a_machine_set_openblas_coretype_is_kept_and_recorded():
    result = _python("import goalgan_core, json, goalgan_core.numerics as n; "
                     "s = n.settings(); print(json.dumps([s['env']['OPENBLAS_CORETYPE'], s['observed']['openblas_core'], "
                     "n.problems()]))", OPENBLAS_CORETYPE="Sandybridge")
    assert json.loads(result.stdout) == ["Sandybridge", "Sandybridge", []], result.stderr


def test_native_mode_leaves_the_kernels_to_the_machine():
    result = _python("import goalgan_core, json, os, goalgan_core.numerics as n; "
                     "print(json.dumps([n.settings()['mode'], os.environ.get('MKL_CBWR')]))", GOALGAN_NUMERICS="native")
    assert json.loads(result.stdout) == ["native", None], result.stderr
    bad = _python("import goalgan_core", GOALGAN_NUMERICS="fast")
    assert bad.returncode != 0 and "GOALGAN_NUMERICS='fast' is not one of pinned, native" in bad.stderr


@pytest.mark.slow
def test_a_run_records_its_numerics_and_resumes_only_under_them(tmp_path):
    from goalgan_core import build_config, run_experiment

    cfg = build_config("point-nd", dim=2, scale="smoke", profile="code")
    run_experiment(cfg, tmp_path / "run", until_iteration=1)
    assert RunStore(tmp_path / "run").read_manifest()["numerics"] == numerics.settings()
    result = _python(f"from goalgan_core.cli import main; raise SystemExit(main(['run', '--env', 'point-nd', '--dim', '2', '--scale', "
                     f"'smoke', '--profile', 'code', '--out', {str(tmp_path / 'run')!r}, '--resume', '--no-progress']))",
                     GOALGAN_NUMERICS="native")
    err = result.stderr.strip()
    assert result.returncode == 2 and "\n" not in err, err
    assert "numerics and this process has native" in err and "GOALGAN_NUMERICS=pinned" in err


@pytest.mark.slow
def test_a_verdict_across_numerics_says_so_and_measures_the_spread_of_the_stored_seeds(tmp_path):
    from goalgan_core import build_config, run_experiment

    for seed in (0, 1, 2):
        cfg = build_config("point-nd", dim=2, scale="smoke", profile="code", seed=seed)
        run_experiment(cfg, tmp_path / f"seed_{seed}")
    store = RunStore(tmp_path / "seed_1")  # seed 1 "stored natively on another machine"
    manifest = store.read_manifest()
    del manifest["numerics"]
    (store.dir / "config.json").write_text(json.dumps(manifest))
    rows = store.read_metrics().to_dict("records")
    rows[2]["coverage"] += 1e-9
    store.write_metrics(rows)
    verdict = reproduce(tmp_path / "seed_1", tmp_path / "again")
    assert not verdict.same_numerics and verdict.first_difference == 2
    stored = {s: RunStore(tmp_path / f"seed_{s}").read_metrics()["coverage"] for s in (0, 1, 2)}
    inside = sum(min(c[i] for c in stored.values()) <= x <= max(c[i] for c in stored.values())
                 for i, x in enumerate(RunStore(tmp_path / "again").read_metrics()["coverage"]))
    assert verdict.spread.seeds == 3 and verdict.spread.inside == inside
    text = str(verdict)
    assert text.startswith("other numerics (stored native (not recorded), recomputed pinned")
    assert f"within the range of the 3 stored seeds of this config at {inside} of 5 outer iterations" in text
    assert f"GOALGAN_NUMERICS=native on the CPU kind it recorded ({numerics.cpu_kind()})" in text


@pytest.mark.slow
def test_the_reference_runs_recompute_bit_for_bit_on_the_cpu_kinds_they_held_on(tmp_path):
    """The check that proves the pin across CPU kinds (docs/figures.md). On a kind not yet in
    results/reference/held_on.json it reports the verdict as the skip reason (make test prints
    skip reasons): add the kind there once it holds, or find the kernel that differs."""
    root = repo_root() / "results"
    runs = reference_runs(root)
    assert ({r.relative_to(root / "reference").parts[2] for r in runs}
            == {"point-maze", "ant-maze", "point-nd-3", "multi-path-maze"})
    routes = {(c.trpo.chunk_rows, c.trpo.products, c.trpo.forward) for c in (RunStore(r).read_config() for r in runs)}
    default = TRPOConfig()
    assert (default.chunk_rows, default.products, default.forward) in routes  # what new runs compute is checked too
    # and the archive's routes and those of the runs under way
    assert {(0, "torch", "torch"), (8192, "torch", "torch"), (8192, "numpy", "torch")} <= routes
    verdicts = [reproduce(run, tmp_path / run.parts[-3]) for run in runs]
    assert all(v.same_numerics for v in verdicts), [str(v) for v in verdicts]
    kind = numerics.cpu_kind()
    held = json.loads((root / "reference" / "held_on.json").read_text())["cpu_kinds"]
    if kind not in held:
        pytest.skip(f"CPU kind {kind!r} not yet checked; here: " + " | ".join(str(v) for v in verdicts))
    assert all(v.first_difference is None for v in verdicts), [str(v) for v in verdicts]


def test_the_cpu_kind_tells_apart_two_cpus_of_one_model_name_and_width(monkeypatch):
    """Two AMD EPYCs of families 25 and 26 share the model name "AMD EPYC" and AVX-512; the pin
    held on both, but a list of where it held must say which was checked."""
    def kind(family, model, flags):
        info = {"vendor_id": "AuthenticAMD", "model name": "AMD EPYC", "cpu family": family, "model": model,
                "flags": flags}
        monkeypatch.setattr(numerics, "cpuinfo", lambda: info)
        return numerics.cpu_kind()

    zen4, zen5, zen3 = kind("25", "17", "fma avx2 avx512f"), kind("26", "2", "fma avx2 avx512f"), kind("25", "1", "avx2")
    assert len({zen4, zen5, zen3}) == 3
    assert zen5 == "AuthenticAMD AMD EPYC, family 26 model 2, AVX-512" and zen3.endswith("AVX2")


def test_the_square_roots_on_the_computing_path_are_the_correctly_rounded_ones():
    """exact.sqrt against Python's math.sqrt (IEEE 754's correctly rounded root; a float32
    input's root in float64, rounded once to float32, is its correctly rounded float32 root):
    every bit, for contiguous, strided and 0-dim tensors of both precisions."""
    import math

    import torch

    from goalgan_core import exact

    values = torch.rand(20_000, generator=torch.Generator().manual_seed(0), dtype=torch.float64) * 10
    for dtype in (torch.float32, torch.float64):
        x = values.to(dtype)
        want = torch.tensor([math.sqrt(float(v)) for v in x], dtype=torch.float64).to(dtype)
        assert torch.equal(exact.sqrt(x), want) and exact.sqrt(x).dtype == dtype
        assert torch.equal(exact.sqrt(x[::3]), want[::3])
        assert all(exact.sqrt(x[i]).shape == () and float(exact.sqrt(x[i])) == float(want[i]) for i in range(50))


def test_the_goal_gans_rmsprop_is_torchs_with_only_the_square_root_changed(monkeypatch):
    """With torch's square root put back, exact.RMSprop takes torch.optim.RMSprop's steps
    bit for bit (same parameters and state after 20 steps from the same gradients): the optimiser
    is torch's, state dicts load either way, and only the root's rounding differs."""
    import torch

    from goalgan_core import exact

    monkeypatch.setattr(exact, "sqrt", torch.sqrt)
    gen = torch.Generator().manual_seed(1)
    ours, theirs = (torch.nn.Linear(5, 3) for _ in range(2))
    theirs.load_state_dict(ours.state_dict())
    opts = [exact.RMSprop(ours.parameters(), lr=1e-3, alpha=0.9, eps=1e-10),
            torch.optim.RMSprop(theirs.parameters(), lr=1e-3, alpha=0.9, eps=1e-10)]
    for _ in range(20):
        x = torch.randn(8, 5, generator=gen)
        for net, opt in zip((ours, theirs), opts):
            opt.zero_grad()
            net(x).pow(2).mean().backward()
            opt.step()
    assert all(torch.equal(a, b) for a, b in zip(ours.state_dict().values(), theirs.state_dict().values()))
    sa, sb = (o.state_dict()["state"] for o in opts)
    assert all(torch.equal(sa[k][f], sb[k][f]) for k in sa for f in ("step", "square_avg"))


@pytest.mark.slow
def test_a_run_of_pin_1_goes_on_under_pin_2_and_a_resume_elsewhere_is_recorded(tmp_path):
    """A run whose record says pin 1 (no version) continues under pin 2, and config.json then says
    from which outer iteration, on which machine and under which numerics; resuming again there
    adds nothing, and a run still refuses other kernels (native)."""
    from goalgan_core import build_config, run_experiment

    cfg = build_config("point-nd", dim=2, scale="smoke", profile="code")
    run_experiment(cfg, tmp_path / "run", until_iteration=2)
    store = RunStore(tmp_path / "run")
    manifest = store.read_manifest()
    del manifest["numerics"]["pin"]
    manifest["machine"] = {**manifest["machine"], "cpu": "another CPU"}
    (store.dir / "config.json").write_text(json.dumps(manifest))
    run_experiment(cfg, tmp_path / "run", resume=True, until_iteration=3)
    resumed = store.read_manifest()["resumed"]
    assert [r["from_outer_iteration"] for r in resumed] == [3]
    assert resumed[0]["numerics"] == numerics.settings() and resumed[0]["numerics"]["pin"] == numerics.PIN == 2
    assert store.read_manifest()["numerics"] == manifest["numerics"]  # the run's own record stays
    run_experiment(cfg, tmp_path / "run", resume=True)
    assert len(store.read_manifest()["resumed"]) == 1
    verdict = reproduce(tmp_path / "run", tmp_path / "again", until_iteration=1)
    assert verdict.resumed_from == 3 and "another machine or pin from outer iteration 3" in str(verdict)
    assert not numerics.upgrades(numerics.settings(), {**numerics.settings(), "pin": 1})
    assert not numerics.upgrades({"mode": "native"}, numerics.settings())
