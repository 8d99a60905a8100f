"""pyproject.toml and environment.yml list the same dependency set."""

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _normalise(req: str) -> str:
    return re.sub(r"\s+", "", req).lower()


def test_environment_yml_matches_pyproject():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    expected = set(project["dependencies"]) | set(project["optional-dependencies"]["notebooks"]) \
        | set(project["optional-dependencies"]["dev"]) | set(project["optional-dependencies"]["cluster"]) \
        | set(project["optional-dependencies"]["logging"]) | set(project["optional-dependencies"]["examples"])
    lines = (ROOT / "environment.yml").read_text().splitlines()
    start = lines.index("  - pip:")
    listed = {line.strip()[2:] for line in lines[start + 1:] if line.strip().startswith("- ")}
    assert {_normalise(r) for r in listed} == {_normalise(r) for r in expected}


def test_torch_is_not_hard_pinned_in_pyproject_but_constrained_for_setup():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    torch_req = [r for r in project["dependencies"] if r.startswith("torch")]
    assert torch_req and "==" not in torch_req[0]
    assert "torch==2.13.0" in (ROOT / "constraints.txt").read_text()
    assert "mujoco==4.0.1" in project["dependencies"]


def test_the_core_library_never_imports_the_study_layer():
    """goalgan_core's core (envs, learner, goals, experiment, run store, ...) is usable without the
    study layer above it: no core module imports goalgan_core.study (the package facade
    __init__ and the CLI sit above both)."""
    import ast
    from pathlib import Path

    package = Path(__file__).parents[1] / "goalgan_core"
    core = [p for p in package.rglob("*.py") if "study" not in p.relative_to(package).parts
            and p.name != "cli.py" and p != package / "__init__.py"]
    assert len(core) > 30
    upward = []
    for path in core:
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [f"{node.module}.{a.name}" for a in node.names] if isinstance(node, ast.ImportFrom) else []
            upward += [f"{path.relative_to(package)}: {n}" for n in names if n.startswith("goalgan_core.study")]
    assert not upward, upward
