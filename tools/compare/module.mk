# tools/compare: the comparison report of every interaction controller in HIL (issues 8, 9;
# docs/comparison.md). `make report-compare` runs hil/scenarios/modes/<task>/<row>.toml (written
# by tools/compare/scenarios.py) in scara-sil — the MuJoCo plant in process, loopback, lockstep —
# two sessions at a time, and counts ctl_step's instructions per tick by replaying each wall
# session under valgrind callgrind (ctl_replay). A benchmark-style report: not in `make test`.
#   make report-compare [COMPARE_ARGS='--tasks wall --rows hybrid,s16'] [COMPARE_DOC=docs/comparison.md]
# The contour tasks (issue 20, docs/comparison.md §7: every mode on a lap of A-F on the contour
# reference, nominal and degraded plant, 192 sessions, ~45 min of sessions on this machine):
#   make report-compare COMPARE_ARGS='--tasks contour [--resume]' COMPARE_DOC=docs/comparison.md
CTL_REPLAY := $(BUILD)/host/tools/compare/ctl_replay
$(BUILD)/host/tools/compare/ctl_replay.o: tools/compare/ctl_replay.c $(CORE_GEN_HDRS)
	@mkdir -p $(@D)
	$(CC) -std=gnu11 $(WARN) $(CFG_host_CFLAGS) -Ifirmware/core -Ifirmware/port/posix -I$(BUILD)/gen \
	  -MMD -MP -c $< -o $@
$(CTL_REPLAY): $(BUILD)/host/tools/compare/ctl_replay.o \
               $(BUILD)/host/posix/firmware/port/posix/params_file.o $(BUILD)/host/libcore.a
	$(CC) -o $@ $^ -lm
-include $(BUILD)/host/tools/compare/ctl_replay.d
ALL_TARGETS += $(CTL_REPLAY)

COMPARE_OUT ?= $(BUILD)/compare
.PHONY: report-compare compare-scenarios
report-compare: $(BUILD)/bin/scara-sil $(CTL_REPLAY) | deps
	PYTHONPATH=$(CURDIR) nice -n 5 $(PY) tools/compare/compare.py --build $(BUILD) --out $(COMPARE_OUT) \
	  $(if $(COMPARE_DOC),--doc $(COMPARE_DOC)) $(COMPARE_ARGS)
# rewrite hil/scenarios/modes/ from tools/compare/scenarios.py
compare-scenarios: | deps
	$(PY) tools/compare/scenarios.py --write

# the report's parts (tools/compare/test_compare.py, ≈ 10 s): scenario files = the generator's
# and valid, the figures of a synthetic session, the replay's command column, and ctl_replay
# bit-exact on a real wall session (and naming the first tick that differs)
.PHONY: test-compare
test-compare: $(BUILD)/bin/scara-sil $(CTL_REPLAY) | deps
	@mkdir -p $(BUILD)/junit
	SCARA_BUILD=$(BUILD) PYTHONPATH=$(CURDIR) $(PY) -m pytest -q -p no:cacheprovider tools/compare/test_compare.py \
	  --junitxml=$(BUILD)/junit/compare.xml -o junit_suite_name=compare
TEST_TARGETS += test-compare
