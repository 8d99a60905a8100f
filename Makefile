# Two commands do all set-up on a fresh machine (see README): `make figures` and `make test`.
VENV := .venv
SCALE ?= quick
PROFILE ?= code
SEEDS ?= 0 1 2
JOBS ?= 2
TEST_WORKERS ?= 2
RESULTS ?= results
REPRODUCED ?= reproduced

.PHONY: venv test figures reproduce study bench clean-venv

$(VENV)/.installed: pyproject.toml constraints.txt scripts/setup_venv.sh
	bash scripts/setup_venv.sh
	touch $@

venv: $(VENV)/.installed

# the suite on $(TEST_WORKERS) pytest-xdist workers; tests sharing an expensive fixture form a group
# (xdist_group) that one worker runs, the longest first (tests/conftest.py)
test: venv
	$(VENV)/bin/python -m pytest -q -p no:cacheprovider -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder

# ends with a spot check: the first outer iteration of the cheapest stored run, recomputed from
# its seed (its verdict is printed; a run stored on another kind of CPU may differ: docs/results.md)
figures: venv
	$(VENV)/bin/goalgan figures --scale $(SCALE) --jobs $(JOBS) --results $(RESULTS)
	-$(VENV)/bin/goalgan reproduce --shipped $(RESULTS) --cheapest 1 --until-iteration 1 --no-progress

# every stored run recomputed from its seed into $(REPRODUCED)/ and compared with the stored one
reproduce: venv
	$(VENV)/bin/goalgan reproduce --shipped $(RESULTS) --out $(REPRODUCED)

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
