#!/usr/bin/env bash
# Create or refresh the project's virtual environment in .venv (used by `make test`, `make figures`).
# torch is installed first, pinned by constraints.txt to the CPU build on this disk.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"
EXTRAS="${EXTRAS:-notebooks,dev,cluster,logging,examples}"
if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -c constraints.txt torch
.venv/bin/python -m pip install --quiet --disable-pip-version-check -c constraints.txt -e ".[${EXTRAS}]"
echo "virtual environment ready: .venv ($(.venv/bin/python -c 'import torch, goalgan_core; print("torch", torch.__version__, "goalgan", goalgan_core.__version__)'))"
