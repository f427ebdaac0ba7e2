# placing: every target sets up what is still missing (scripts/bootstrap.sh), then runs.
SHELL := /bin/bash
ENV := source ./env.sh &&
PYTEST_WORKERS ?= 2

.PHONY: setup test demo lint fuzz bags soak bench-perception eval-perception bench-planner eval-planner figures clean

setup:
	@scripts/bootstrap.sh

test: setup
	@$(ENV) python -m pytest -n $(PYTEST_WORKERS) -q $(PYTEST_ARGS)

lint: setup
	@$(ENV) python -m pytest -q -m linter test/test_linters.py

fuzz: setup
	@$(ENV) PLACING_FUZZ_EXAMPLES=$${PLACING_FUZZ_EXAMPLES:-10000} python -m pytest -q test/msg_adapters/test_fuzz.py

bench-perception: setup
	@$(ENV) python -m placing_eval.perception.bench $(ARGS)

eval-perception: setup
	@$(ENV) python -m placing_eval.perception.evaluate $(ARGS)

bench-planner: setup
	@$(ENV) python -m placing_eval.planner.bench_chapter4 $(ARGS)

eval-planner: setup
	@$(ENV) python -m placing_eval.planner.physics $(ARGS)

figures: setup
	@$(ENV) python -m placing_eval.perception.figures --bag bags/semi_filled --frame 9 --out out/figures
	@$(ENV) python -m placing_eval.perception.figures --calibration --out out/figures
	@$(ENV) python -m placing_eval.planner.reach_figure --out out/figures

soak: setup
	@$(ENV) python -m placing_eval.tools.soak --minutes $${SOAK_MINUTES:-10}

bags: setup
	@$(ENV) python -m placing_eval.sim.generate --out bags/ --force

# make demo [BAG=bags/semi_filled] [OBJECT=water_bottles] [BUDGET=10] [ROLLOUTS=500] [CANDIDATES=3]
demo: setup
	@$(ENV) python -m placing_eval.tools.demo $(if $(BAG),--bag $(BAG)) $(if $(OBJECT),--object $(OBJECT)) \
	  $(if $(BUDGET),--budget $(BUDGET)) $(if $(ROLLOUTS),--rollouts $(ROLLOUTS)) \
	  $(if $(CANDIDATES),--candidates $(CANDIDATES)) $(DEMO_ARGS)

clean:
	rm -rf .venv env.sh build install log
