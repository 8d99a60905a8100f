"""The numerics pin: which numerical kernels every computing process uses, whatever its CPU.

numpy's OpenBLAS, numpy's own SIMD loops, torch's vectorised ATen code, torch's MKL and oneDNN all
choose their kernels from the CPU they find at load time, and different kernels sum in different
orders. So the same config and seed give other numbers on another CPU kind from the first
matrix product on. The pin names one choice for each library, made for x86-64 CPUs with AVX2 and
FMA (x86-64-v3: every AMD and Intel server CPU since 2013-2015), and sets it in the environment
before the libraries load:

==========================  ===================  ==============================================
variable                    value                what it chooses
==========================  ===================  ==============================================
``OPENBLAS_CORETYPE``       ``Haswell``          numpy's BLAS kernels (AVX2, not SkylakeX's AVX-512)
``NPY_DISABLE_CPU_FEATURES``  the AVX-512 targets  numpy's own SIMD loops at AVX2 (tanh, exp, sums)
``ATEN_CPU_CAPABILITY``     ``avx2``             torch's vectorised kernels
``MKL_CBWR``                ``COMPATIBLE``       torch's BLAS (MKL) in its conditional numerical
                                                 reproducibility branch; on AMD CPUs MKL honours
                                                 only this branch (AVX2 and the others fall back
                                                 to its automatic choice, read back by
                                                 ``mkl_branch``)
``ONEDNN_MAX_CPU_ISA``      ``AVX2``             torch's oneDNN kernels
==========================  ===================  ==============================================

MuJoCo is built for one instruction set and does not dispatch at run time, so it needs no pin.

One kernel is not chosen by any variable: torch's square root of a CPU tensor returns other bits on
other CPU kinds, whatever the table says. The computing path takes its square roots from numpy
instead (``goalgan_core.exact``: correctly rounded, the same on every CPU); that is the pin's version 2
(``PIN``), which every pinned run records.

``import goalgan_core`` applies the pin (``apply``) before it imports numpy or torch, so every
process that computes (``goalgan run``, sweep and Ray workers, ``goalgan reproduce``, notebooks,
the tests) computes with it, and processes it starts inherit it. Two exceptions:

* ``OPENBLAS_CORETYPE`` and ``OPENBLAS_L2_SIZE`` already set by the machine's environment are
  left as they are (some processors need them to compute correctly); ``settings`` then records
  the kernel OpenBLAS really took.
* ``GOALGAN_NUMERICS=native`` leaves every library to its own choice (this CPU's fastest kernels;
  bit-identical only on the same CPU kind).

Where numpy or torch were loaded before ``goalgan_core`` with other settings, the pin cannot take
effect any more; ``check`` (called before a run computes) then stops with one line saying so,
instead of computing silently with other kernels. Every run records ``settings()`` in its
config.json beside ``machine``; a resumed run must continue under the numerics it started with.
"""

from __future__ import annotations

import ctypes
import os
import platform
import sys
from importlib import metadata
from pathlib import Path

from goalgan_core.errors import ConfigError

MODE_VAR = "GOALGAN_NUMERICS"
"""``pinned`` (the default) or ``native``."""

MODES = ("pinned", "native")

PIN = 2
"""The pin's version, recorded with every pinned run: 1, the environment table above alone; 2,
also the correctly rounded square roots of ``goalgan_core.exact`` (torch's own square root returns
other bits on other CPU kinds, under the table too). A run started under pin 1 may continue
under pin 2 (``upgrades``); the run store records from which outer iteration."""

OPENBLAS_CORE = "Haswell"
"""OpenBLAS's kernel family under the pin (threadpoolctl reports it as the BLAS 'architecture')."""

LEFT_TO_MACHINE = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
"""Set by some machines for correctness: a value already in the environment is kept."""

MKL_BRANCHES = {1: "off", 2: "auto", 3: "COMPATIBLE", 4: "SSE2", 6: "SSSE3", 7: "SSE4_1", 8: "SSE4_2",
                9: "AVX", 10: "AVX2", 12: "AVX512", 14: "AVX512_E1"}
"""MKL's branch codes (mkl_cbwr.h), as ``mkl_cbwr_get(MKL_CBWR_BRANCH)`` returns them."""


def _numpy_avx512_targets() -> str:
    """numpy's AVX-512 dispatch targets by their names in the installed numpy (read from its
    metadata, so numpy is not imported): numpy 2.4 groups them as X86_V4."""
    try:
        major, minor = (int(p) for p in metadata.version("numpy").split(".")[:2])
    except (metadata.PackageNotFoundError, ValueError):
        major, minor = 2, 4
    if (major, minor) >= (2, 4):
        return "X86_V4 AVX512_ICL AVX512_SPR"
    return "AVX512F AVX512CD AVX512_KNL AVX512_KNM AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR"


def pin_values() -> dict[str, str]:
    """The environment of the pin (the table above)."""
    return {"OPENBLAS_CORETYPE": OPENBLAS_CORE, "NPY_DISABLE_CPU_FEATURES": _numpy_avx512_targets(),
            "ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "COMPATIBLE", "ONEDNN_MAX_CPU_ISA": "AVX2"}


def mode() -> str:
    value = os.environ.get(MODE_VAR, "pinned").strip().lower() or "pinned"
    if value not in MODES:
        raise ConfigError(f"{MODE_VAR}={value!r} is not one of {', '.join(MODES)} (unset: pinned)")
    return value


def cpuinfo() -> dict[str, str]:
    """The first processor's entries of /proc/cpuinfo (empty where there is none)."""
    info: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            info.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    return info


def unsupported_reason() -> str | None:
    """Why this machine cannot run the pinned kernels (None: it can)."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return f"the pin is for x86-64 CPUs and this is {platform.machine()}"
    flags = set(cpuinfo().get("flags", "").split())
    if flags and not {"avx2", "fma"} <= flags:
        return "the pin needs a CPU with AVX2 and FMA, which this one lacks"
    return None


_STATE: dict[str, object] = {}
"""What ``apply`` found: the mode, and the libraries already loaded before it could set the pin."""


def apply() -> None:
    """Put the pin into this process's environment before numpy and torch load (idempotent).

    Libraries already imported keep what they chose; ``check`` reports them."""
    if _STATE:
        return
    chosen = mode()
    reason = unsupported_reason() if chosen == "pinned" else None
    _STATE.update(mode=chosen, unsupported=reason, preloaded=[], kept=[])
    if chosen != "pinned" or reason:
        return
    for name, value in pin_values().items():
        if name in LEFT_TO_MACHINE and os.environ.get(name):
            _STATE["kept"].append(name)
            continue
        os.environ[name] = value
    _STATE["preloaded"] = [m for m in ("numpy", "torch") if m in sys.modules]


def mkl_branch() -> str:
    """MKL's numerical-reproducibility branch as torch's MKL reports it ('n/a' without MKL)."""
    import torch

    try:
        lib = ctypes.CDLL(str(Path(torch.__file__).parent / "lib" / "libtorch_cpu.so"))
        get = lib.mkl_serv_cbwr_get
    except (OSError, AttributeError):
        return "n/a"
    get.restype, get.argtypes = ctypes.c_int, [ctypes.c_int]
    return MKL_BRANCHES.get(get(1), str(get(1)))


def _openblas_core() -> str:
    """The kernel family of the loaded OpenBLAS builds (numpy's, and scipy's once scikit-learn or
    rliable loaded it): one name when they agree, as they do under the pin."""
    from threadpoolctl import threadpool_info

    cores = [i.get("architecture", "?") for i in threadpool_info() if i.get("internal_api") == "openblas"]
    return ", ".join(dict.fromkeys(cores)) or "n/a"


def _numpy_avx512() -> bool:
    """Whether numpy's own loops may dispatch to AVX-512 in this process.

    numpy's loops are chosen among its dispatch targets (``__cpu_dispatch__``); a target switched
    off by ``NPY_DISABLE_CPU_FEATURES`` reads False in ``__cpu_features__``, while the CPU's own
    AVX-512 features (AVX512F, ...) still read True there. So the targets are what is read back."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    return any(__cpu_features__.get(t, False) for t in __cpu_dispatch__ if t.startswith("AVX512") or t == "X86_V4")


def observed() -> dict[str, str]:
    """The kernels the loaded libraries really use, read back from each."""
    import torch

    return {"openblas_core": _openblas_core(), "numpy_avx512": str(_numpy_avx512()).lower(),
            "torch_cpu_capability": str(torch.backends.cpu.get_cpu_capability()).lower(),
            "mkl_branch": mkl_branch()}


def expected() -> dict[str, str]:
    """What ``observed`` reads under the pin."""
    return {"openblas_core": OPENBLAS_CORE, "numpy_avx512": "false", "torch_cpu_capability": "avx2",
            "mkl_branch": "COMPATIBLE"}


def settings() -> dict[str, object]:
    """What config.json records beside ``machine``: the mode, the pin's environment as this
    process has it, and the kernels read back from the libraries."""
    apply()
    env = {name: os.environ.get(name, "") for name in (*pin_values(), "OPENBLAS_L2_SIZE")}
    out: dict[str, object] = {"mode": str(_STATE["mode"]), "env": env, "observed": observed()}
    if _STATE["mode"] == "pinned" and _STATE["unsupported"]:
        out["mode"] = "native"
        out["why_native"] = str(_STATE["unsupported"])
    if out["mode"] == "pinned":
        out["pin"] = PIN
    return out


def problems() -> list[str]:
    """Where this process's kernels are not the pin's (empty: pinned, or native by choice)."""
    apply()
    if _STATE["mode"] != "pinned" or _STATE["unsupported"]:
        return []
    seen, want = observed(), expected()
    wrong = [f"{k} is {seen[k]} (pin: {want[k]})" for k in want if seen[k] != want[k]]
    if "OPENBLAS_CORETYPE" in _STATE["kept"]:  # the machine's own choice stands, whatever it is
        wrong = [w for w in wrong if not w.startswith("openblas_core")]
    return wrong


def check() -> None:
    """Stop with one line where the pin could not take effect (libraries loaded before it)."""
    wrong = problems()
    if wrong:
        early = " and ".join(_STATE["preloaded"]) or "a library"
        raise ConfigError(f"the numerics pin did not take effect ({'; '.join(wrong)}): {early} loaded before "
                          f"goalgan_core; import goalgan_core first (or set {MODE_VAR}=native to compute with "
                          "this machine's own kernels, bit-identical only on this CPU kind)")


def _key(s: dict | None) -> tuple:
    if not s or s.get("mode") != "pinned":
        return ("native",)
    return ("pinned", int(s.get("pin", 1)), tuple(sorted((s.get("observed") or {}).items())))


def same(stored: dict | None, current: dict | None) -> bool:
    """Whether two runs' recorded numerics choose the same kernels (a run without a record was
    computed natively; a pinned record without a version, under pin 1)."""
    return _key(stored) == _key(current)


def upgrades(stored: dict | None, current: dict | None) -> bool:
    """Whether ``current`` is ``stored``'s pin at a later version, with the same kernels read back:
    a run may go on that way (pin 1 did not give the same bits on other CPU kinds either)."""
    a, b = _key(stored), _key(current)
    return a[0] == b[0] == "pinned" and a[1] < b[1] and a[2] == b[2]


def describe(s: dict | None) -> str:
    """One phrase for a verdict: 'pinned (...)' or 'native'."""
    if not s:
        return "native (not recorded)"
    seen = s.get("observed") or {}
    mode = f"pinned (pin {s.get('pin', 1)}, " if s.get("mode") == "pinned" else f"{s.get('mode', '?')} ("
    return mode + ", ".join(f"{k} {v}" for k, v in sorted(seen.items())) + ")"


def cpu_kind() -> str:
    """This CPU's kind, as ``results/reference/held_on.json`` lists those the reference runs held
    on: vendor, model name, family and model numbers, and the widest vector extension its
    libraries would pick without the pin. The numbers are needed: two AMD EPYCs of other families
    (25 and 26) share their model name and vector width."""
    info = cpuinfo()
    flags = set(info.get("flags", "").split())
    width = "AVX-512" if "avx512f" in flags else "AVX2" if "avx2" in flags else "no AVX2"
    numbers = f"family {info.get('cpu family', '?')} model {info.get('model', '?')}"
    return f"{info.get('vendor_id', platform.machine())} {info.get('model name', platform.processor())}, {numbers}, {width}"
