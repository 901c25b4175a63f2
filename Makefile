# scara-fc — top-level build.  `make` builds, `make test` runs every test, `make hil` runs the
# default HIL session, `make cross` builds the Cortex-M4F image.  See docs/conventions.md for
# how folders plug in (module.mk fragments).
.DEFAULT_GOAL := all
SHELL := /bin/bash

BUILD ?= build
ALL_TARGETS :=
TEST_TARGETS :=
BENCH_TARGETS :=
LINT_SRCS :=

include mk/flags.mk
include mk/deps.mk
include mk/help.mk
MODULE_MKS := $(sort $(wildcard */module.mk */*/module.mk */*/*/module.mk))
include $(MODULE_MKS)
# after the fragments, so that generated headers they declare (CORE_GEN_HDRS) are known
include mk/core.mk
include mk/unit.mk
include mk/cross.mk
# the live view and the session video (docs/live-view.md)
include mk/live.mk
# last: it lints every file the fragments and mk/*.mk added to LINT_SRCS
include mk/lint.mk

.PHONY: all build-all gen test bench clean
# `make` first makes sure the dependencies are there (`make deps`, fast when they are), then
# generates every generated header and source (`gen`), then builds.  Each step is a sub-make, so
# that `make -j2 all test` cannot build the same file twice at once, and so that a rule whose
# prerequisites were expanded before another fragment appended to CORE_GEN_HDRS still finds the
# generated headers on a fresh clone.
all: deps ## host build: deps, generated files, then the core library per configuration, tools, plant, tests
	@$(MAKE) --no-print-directory gen && $(MAKE) --no-print-directory build-all
build-all: $(ALL_TARGETS) ## the build without deps and gen (make all runs it)
# GEN_HDRS: generated files (headers, sources) a fragment wants made before anything compiles.
# (hil/bus/module.mk adds its generated codec to GEN_HDRS.)  HIL_LCM_H: hil/module.mk's generated
# LCM types (included here so that firmware/port/posix, included before hil/, finds them).
gen: $(sort $(CORE_GEN_HDRS) $(CORE_GEN_SRCS) $(GEN_HDRS) $(HIL_LCM_H)) ## every generated header and source (codec, LCM types, parameter table, model)

# `make test` builds what it can (-k) and runs every test target even if an earlier one failed
# (-k); JUnit XML of this run only (the folder is emptied first); the summary says what failed
# and the exit status is non-zero if anything did (a build failure counts as a failure); its
# last line is `summary: N passed, M failed`.
# With `make all test` on one command line, `all` finishes first (order-only prerequisite).
test: deps | $(filter all,$(MAKECMDGOALS)) ## every test target (-k), JUnit under build/junit, last line `summary: N passed, M failed`
	@rm -rf $(BUILD)/junit; mkdir -p $(BUILD)/junit; \
	  $(MAKE) --no-print-directory -k gen; rcg=$$?; \
	  $(MAKE) --no-print-directory -k build-all; rc0=$$?; [ $$rcg -eq 0 ] || rc0=$$rcg; \
	  $(MAKE) --no-print-directory -k $(TEST_TARGETS) ; rc=$$?; \
	  $(PY) tools/test_summary.py $(BUILD)/junit $$([ $$rc0 -ne 0 ] && echo --build-failed) \
	    $$([ $$rc -ne 0 ] && echo --targets-failed)

# Benchmarks print figures; they are never part of `make test`.
bench: all ## every benchmark (figures, never part of make test)
	@$(MAKE) --no-print-directory $(BENCH_TARGETS)

clean: ## remove the build folder (BUILD, default build/)
	rm -rf $(BUILD)
