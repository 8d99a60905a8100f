# Two commands do all set-up on a fresh machine (see README): `make figures` and `make test`.
VENV := .venv
SCALE ?= quick
PROFILE ?= code
SEEDS ?= 0 1 2
JOBS ?= 2
RESULTS ?= results

.PHONY: venv test figures study bench clean-venv

$(VENV)/.installed: pyproject.toml constraints.txt scripts/setup_venv.sh
	bash scripts/setup_venv.sh
	touch $@

venv: $(VENV)/.installed

test: venv
	$(VENV)/bin/python -m pytest -q -p no:cacheprovider

figures: venv
	$(VENV)/bin/goalgan figures --scale $(SCALE) --jobs $(JOBS) --results $(RESULTS)

study: venv
	$(VENV)/bin/goalgan study --scale $(SCALE) --profile $(PROFILE) --seeds $(SEEDS) --jobs $(JOBS) --results $(RESULTS) --figures study_figures

bench: venv
	EXTRAS=bench bash scripts/setup_venv.sh
	$(VENV)/bin/python benchmarks/run.py
	$(VENV)/bin/python benchmarks/sweep.py
	$(VENV)/bin/python benchmarks/ant.py
	$(VENV)/bin/python benchmarks/ant_iteration.py --env ant-maze
	$(VENV)/bin/python benchmarks/ant_iteration.py --env free-ant

clean-venv:
	rm -rf $(VENV)
