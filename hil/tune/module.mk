# hil/tune: an Optuna study over the force loop's gains on the campaign engine (python -m hil.tune;
# docs/tuning-optuna.md).
#
#   make test-tune   the study's tests (tests/tune: trial 0 = the defaults, the SQLite storage
#                    resumes, the parameter file loads, bad search spaces refused); JUnit in
#                    $(BUILD)/junit/tune.xml
#   make tune [TUNE_TRIALS=20] [TUNE_OUT=sessions/tune] [TUNE_ARGS=--workers 2]
#                    the study itself (12 sessions a trial, about a minute each on 2 CPUs); never
#                    part of `make test`
TUNE_TRIALS ?= 20
TUNE_OUT ?= sessions/tune
TUNE_ARGS ?=

.PHONY: test-tune tune
test-tune: $(CAMPAIGN_BINS) | deps
	@mkdir -p $(BUILD)/junit
	BUILD=$(BUILD) PYTHONPATH=$(CURDIR) $(PY) -m pytest -q -p no:cacheprovider tests/tune \
	  --junitxml=$(BUILD)/junit/tune.xml

tune: $(CAMPAIGN_BINS) | deps
	PYTHONPATH=$(CURDIR) $(PY) -m hil.tune --out $(TUNE_OUT) --trials $(TUNE_TRIALS) --build $(BUILD) --no-build $(TUNE_ARGS)

TEST_TARGETS += test-tune
