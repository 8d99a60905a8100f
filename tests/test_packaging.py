"""pyproject.toml and environment.yml list the same dependency set."""

import re
import tomllib
from pathlib import Path

import pytest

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


def _imports(path):
    """The goalgan_core modules a file imports, anywhere in it (functions included), except under
    ``if TYPE_CHECKING:``, which never runs; each with whether it is at the module's top level."""
    import ast

    tree = ast.parse(path.read_text())
    hidden = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
              for n in ast.walk(node)}
    top = {id(n) for n in tree.body}
    for node in ast.walk(tree):
        if id(node) in hidden:
            continue
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = [f"{node.module}.{a.name}" for a in node.names]
        else:
            continue
        yield from ((n, id(node) in top) for n in names if n.startswith("goalgan_core"))


def _module_graph():
    """module -> the goalgan_core modules it imports (a package's own submodules left out)."""
    from pathlib import Path

    package = Path(__file__).parents[1] / "goalgan_core"
    paths = {".".join(p.relative_to(package.parent).with_suffix("").parts).removesuffix(".__init__"): p
             for p in package.rglob("*.py")}

    def module_of(name):
        while name not in paths:
            name = name.rpartition(".")[0]
        return name

    return {m: {(module_of(n), top) for n, top in _imports(p)} - {(m, True), (m, False)} for m, p in paths.items()}


def test_the_core_library_never_imports_the_study_layer():
    """goalgan_core's core (envs, learner, goals, experiment, run store, ...) is usable without the
    study layer above it: no core module imports goalgan_core.study. The package facade
    (``goalgan_core/__init__``) and the CLI sit above both: they import the study layer only
    inside the functions that need it (``load_runs``; the study commands), so ``import
    goalgan_core`` does not load it."""
    graph = _module_graph()
    core = [m for m in graph if not m.startswith("goalgan_core.study") and m not in ("goalgan_core", "goalgan_core.cli")]
    assert len(core) > 30
    upward = [f"{m}: {n}" for m in core for n, _ in graph[m] if n.startswith("goalgan_core.study")]
    assert not upward, upward
    facade = [n for m in ("goalgan_core", "goalgan_core.cli") for n, top in graph[m]
              if top and n.startswith("goalgan_core.study")]
    assert not facade, facade


def test_the_goal_generators_and_the_learner_never_import_each_other():
    """Goals and Learner are side by side: a teacher that trains a policy of its own gets it from
    the TeacherContext, and what both need (the correctly rounded square root) lives below them
    (``goalgan_core.exact``)."""
    graph = _module_graph()
    goals = [m for m in graph if m.startswith("goalgan_core.goals")]
    learner = [m for m in graph if m.startswith("goalgan_core.learner")]
    assert goals and learner
    crossing = [f"{m}: {n}" for m in goals for n, _ in graph[m] if n.startswith("goalgan_core.learner")]
    crossing += [f"{m}: {n}" for m in learner for n, _ in graph[m] if n.startswith("goalgan_core.goals")]
    assert not crossing, crossing


@pytest.mark.slow
def test_importing_the_package_does_not_load_the_study_layer():
    import subprocess
    import sys

    code = "import sys, goalgan_core; print(sorted(m for m in sys.modules if m.startswith('goalgan_core.study')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_import_graph_has_no_circle():
    """No module imports, even inside a function, a module that imports it back, directly or
    through others: each layer can be read and tested without the ones above it."""
    graph = {m: {n for n, _ in edges if not m.startswith(n + ".")} for m, edges in _module_graph().items()}
    graph = {m: {n for n in edges if n != "goalgan_core"} for m, edges in graph.items()}  # the facade is the root
    state, circles = {}, []

    def visit(m, trail):
        state[m] = "open"
        for n in sorted(graph.get(m, ())):
            if state.get(n) == "open":
                circles.append(trail[trail.index(n):] + [n])
            elif n not in state:
                visit(n, trail + [n])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not circles, circles
