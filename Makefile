# Two commands do all set-up on a fresh machine (see README): `make figures` and `make test`.
VENV := .venv
SCALE ?= quick
PROFILE ?= code
SEEDS ?= 0 1 2
JOBS ?= 2
TEST_WORKERS ?= 2
RESULTS ?= results
REPRODUCED ?= reproduced

.PHONY: venv test figures paper-figures reproduce study bench grid clean-venv

$(VENV)/.installed: pyproject.toml constraints.txt scripts/setup_venv.sh
	bash scripts/setup_venv.sh
	touch $@

venv: $(VENV)/.installed

# the suite on $(TEST_WORKERS) pytest-xdist workers; tests sharing an expensive fixture form a group
# (xdist_group) that one worker runs, the longest first (tests/conftest.py); ends with the 15 slowest tests
test: venv
	$(VENV)/bin/python -m pytest -q -rs -p no:cacheprovider --durations=15 -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder

# ends with two checks whose verdicts are printed (docs/figures.md): the reference runs recomputed
# bit for bit under the numerics pin, and the first outer iteration of the shipped run the README's
# command gives (Goal GAN on the point maze, seed 0: GAN, TRPO and policy kernels), whose verdict
# names the numerics it was stored with
SPOT_CHECK ?= $(RESULTS)/quick/code/point-maze/goal-gan/seed_0
figures: venv
	$(VENV)/bin/goalgan figures --scale $(SCALE) --jobs $(JOBS) --results $(RESULTS)
	-$(VENV)/bin/goalgan reproduce --reference $(RESULTS) --jobs $(JOBS) --no-progress
	-$(VENV)/bin/goalgan reproduce $(SPOT_CHECK) --until-iteration 1 --no-progress

# the paper-scale figures that have paper-budget runs (docs/ant.md), redrawn into paper_figures/paper/
# from the runs as far as they got; computes nothing
PAPER_FIGURES := fig02_ant_learning_curves,fig03_antmaze_goals,supp09_freeant_goals,supp12_multipath_curves,supp13_sagg_riac
paper-figures: venv
	$(VENV)/bin/goalgan figures --scale paper --only $(PAPER_FIGURES) --jobs $(JOBS) --results $(RESULTS) --no-compute --unfinished

# every stored run recomputed from its seed into $(REPRODUCED)/ and compared with the stored one;
# UNTIL=K compares the first K outer iterations of each only
UNTIL ?=
reproduce: venv
	$(VENV)/bin/goalgan reproduce --shipped $(RESULTS) --out $(REPRODUCED) $(if $(UNTIL),--until-iteration $(UNTIL))

# the study's long grids (goalgan grid --help): NAME=canonical (the recompute of stale shipped runs,
# docs/figures.md), teacher-grid (docs/results.md), ant-quick-grid and ant-queue (docs/ant.md); one
# run at a time at one thread until MINUTES have passed; run it again to continue (on any machine:
# commit results/ as it stands)
MINUTES ?= 120
NAME ?= canonical
grid: venv
	$(VENV)/bin/goalgan grid $(NAME) --out $(RESULTS) --jobs 1 --threads 1 --minutes $(MINUTES)

study: venv
	$(VENV)/bin/goalgan study --scale $(SCALE) --profile $(PROFILE) --seeds $(SEEDS) --jobs $(JOBS) --results $(RESULTS) --figures study_figures

bench: venv
	EXTRAS=bench bash scripts/setup_venv.sh
	$(VENV)/bin/python benchmarks/run.py
	$(VENV)/bin/python benchmarks/sweep.py
	$(VENV)/bin/python benchmarks/ant.py
	$(VENV)/bin/python benchmarks/ant_iteration.py --env ant-maze
	$(VENV)/bin/python benchmarks/ant_iteration.py --env free-ant
	$(VENV)/bin/python benchmarks/blas_products.py
	$(VENV)/bin/python benchmarks/trpo_routes.py
	$(VENV)/bin/python benchmarks/numerics.py
	$(VENV)/bin/python benchmarks/aggregate.py
	$(VENV)/bin/python benchmarks/tables.py

clean-venv:
	rm -rf $(VENV)
