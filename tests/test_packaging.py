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
