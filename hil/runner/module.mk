# hil/runner: the HIL session runner (Python, from .venv).  docs/scenarios.md, docs/report.md.
#
#   make hil                    the default session (hil/scenarios/default.toml); prints where the
#                               report is.  HIL_SCENARIO=file.toml and HIL_OUT=dir override.
#   make hil-paper              the paper's suite A-F (paper/: λ = 1 as published; paper-default/:
#                               the project's default ILC memory) and a summary table
#   make test-runner            the runner's own tests (pytest, JUnit in $(BUILD)/junit/runner.xml)
# The runner builds the process binaries it needs itself (make BUILD=$(BUILD) <binary>).
HIL_SCENARIO ?= hil/scenarios/default.toml
HIL_OUT ?=
HIL_PAPER_OUT ?= sessions/paper-$(shell date -u +%Y%m%d-%H%M%S)
HIL_RUN_ENV := HIL_PYTHON=$(CURDIR)/$(PY)

.PHONY: hil hil-paper test-runner
hil: deps
	@$(HIL_RUN_ENV) hil/run $(HIL_SCENARIO) --build $(BUILD) $(if $(HIL_OUT),--out $(HIL_OUT) --force)

hil-paper: deps
	@PYTHONPATH=$(CURDIR) $(PY) -m hil.runner.suite --build $(BUILD) --out $(HIL_PAPER_OUT) \
	  $(sort $(wildcard hil/scenarios/paper/*.toml)) $(sort $(wildcard hil/scenarios/paper-default/*.toml))

test-runner: deps
	@mkdir -p $(BUILD)/junit
	BUILD=$(BUILD) PYTHONPATH=$(CURDIR) $(PY) -m pytest -q -p no:cacheprovider tests/runner --junitxml=$(BUILD)/junit/runner.xml

TEST_TARGETS += test-runner

# the paper's suite and the user outlines with the ILC off, the paper's literal ILC and the path
# index (repetitions 1, 10, 50), the learnable floor and the session speed, recorded in
# docs/hil-results.md (BENCH_HIL_ARGS: e.g. --reps 10 --long-reps 0 for a shorter run)
.PHONY: bench-hil
bench-hil: deps
	PYTHONPATH=$(CURDIR) BUILD=$(BUILD) $(PY) -m hil.runner.bench --build $(BUILD) $(BENCH_HIL_ARGS)
BENCH_TARGETS += bench-hil
