# firmware/params: the controller's parameter table and gain schedule, generated into the core
# library, plus the controller's own check, determinism and benchmark targets.
#   $(BUILD)/gen/params_gen.[ch]   params_t, defaults, ranges, metadata (tools/gen_params.py)
#   $(BUILD)/gen/gsched_table.h    gain-schedule table from the arm model (tools/gen_schedule.py)
# The generators use only the Python standard library.
GEN_PY ?= python3
PARAMS_TABLE := firmware/params/params.csv
PARAMS_GEN := $(BUILD)/gen/params_gen.h $(BUILD)/gen/params_gen.c
$(PARAMS_GEN) &: $(PARAMS_TABLE) tools/gen_params.py firmware/facts/modes.csv hil/facts.py
	@mkdir -p $(BUILD)/gen
	$(GEN_PY) tools/gen_params.py $(PARAMS_TABLE) --out-dir $(BUILD)/gen
	@touch $(PARAMS_GEN)
GSCHED_MODEL := $(wildcard sim/models/scara.xml sim/models/plant.cfg) firmware/params/arm.cfg
$(BUILD)/gen/gsched_table.h: $(GSCHED_MODEL) tools/gen_schedule.py
	@mkdir -p $(BUILD)/gen
	$(GEN_PY) tools/gen_schedule.py --out $@
	@touch $@
CORE_GEN_SRCS += $(BUILD)/gen/params_gen.c
CORE_GEN_HDRS += $(BUILD)/gen/params_gen.h $(BUILD)/gen/gsched_table.h

# docs/parameters.md carries the table generated from params.csv: make test fails when stale.
.PHONY: check-params-doc update-params-doc
check-params-doc:
	$(GEN_PY) tools/gen_params.py $(PARAMS_TABLE) --check-doc docs/parameters.md
update-params-doc:
	$(GEN_PY) tools/gen_params.py $(PARAMS_TABLE) --update-doc docs/parameters.md
TEST_TARGETS += check-params-doc

# The posix parameter-file loader, linked into its unit test (and by the posix port).
define params_file_cfg
$(BUILD)/$(1)/firmware/port/posix/params_file.o: firmware/port/posix/params_file.c firmware/port/posix/params_file.h $$(CORE_GEN_HDRS)
	@mkdir -p $$(@D)
	$$(CC) -std=c11 $$(WARN) $$(CFG_$(1)_CFLAGS) $$(CPPFLAGS_COMMON) -Ifirmware/port/posix -c $$< -o $$@
$(BUILD)/$(1)/tests/test_params_file: $(BUILD)/$(1)/firmware/port/posix/params_file.o
-include $(BUILD)/$(1)/firmware/port/posix/params_file.d
endef
$(foreach c,host o0 asan,$(eval $(call params_file_cfg,$(c))))
TEST_params_file_EXTRA := firmware/port/posix/params_file.o
LINT_SRCS += firmware/port/posix/params_file.c

# Determinism: the controller equivalence test prints a hash of every output of its scripted +
# randomized sequence; the host (-O2), o0 (-O0) and asan (-O1, sanitizers) builds must agree.
.PHONY: test-ctl-determinism
test-ctl-determinism: $(BUILD)/host/tests/test_ctl_equiv $(BUILD)/o0/tests/test_ctl_equiv $(BUILD)/asan/tests/test_ctl_equiv
	@mkdir -p $(BUILD)/junit; j=$(BUILD)/junit/ctl-determinism.xml; rc=0; msg=""; \
	  for c in host o0 asan; do rm -f $(BUILD)/$$c/ctl_equiv.hash; \
	    CTL_HASH_FILE=$(BUILD)/$$c/ctl_equiv.hash $(BUILD)/$$c/tests/test_ctl_equiv >/dev/null 2>&1 || \
	      { msg="$$c run failed"; rc=1; }; \
	    echo "$$c: $$(cat $(BUILD)/$$c/ctl_equiv.hash 2>/dev/null)"; done; \
	  if [ $$rc = 0 ] && [ "$$(sort -u $(BUILD)/host/ctl_equiv.hash $(BUILD)/o0/ctl_equiv.hash $(BUILD)/asan/ctl_equiv.hash | wc -l)" != 1 ]; then \
	    msg="the outputs differ between builds"; rc=1; fi; \
	  { echo '<?xml version="1.0" encoding="UTF-8"?>'; echo '<testsuites><testsuite name="ctl-determinism">'; \
	    if [ $$rc = 0 ]; then echo '<testcase name="bit-identical outputs host/o0/asan"/>'; \
	    else echo "<testcase name=\"bit-identical outputs host/o0/asan\"><failure message=\"$$msg\"/></testcase>"; fi; \
	    echo '</testsuite></testsuites>'; } > $$j; \
	  if [ $$rc != 0 ]; then echo "test-ctl-determinism: FAILED: $$msg"; exit 1; fi; \
	  echo "test-ctl-determinism: bit-identical outputs in host, o0 and asan builds"
TEST_TARGETS += test-ctl-determinism

# Instructions per ctl_step (valgrind callgrind): worst and median over a recorded sequence.
BENCH_CTL := $(BUILD)/host/tests/bench/bench_ctl
$(BUILD)/host/tests/bench/bench_ctl.o: tests/bench/bench_ctl.c $(CORE_GEN_HDRS)
	@mkdir -p $(@D)
	$(CC) -std=c11 $(WARN) -Wno-conversion $(CFG_host_CFLAGS) $(TEST_CPPFLAGS) -c $< -o $@
$(BENCH_CTL): $(BUILD)/host/tests/bench/bench_ctl.o $(BUILD)/host/libcore.a
	$(CC) -o $@ $^ -lm
.PHONY: bench-ctl
bench-ctl: $(BENCH_CTL)
	@$(GEN_PY) tools/bench_ctl.py --bin $(BENCH_CTL) --out-dir $(BUILD)/bench-ctl
	@$(GEN_PY) tools/bench_ctl.py --bin $(BENCH_CTL) --out-dir $(BUILD)/bench-ctl --no-ilc
BENCH_TARGETS += bench-ctl

# The generators refuse bad tables and models with a clear message (tests/tools/test_ctl_generators.py).
.PHONY: test-ctl-generators
test-ctl-generators:
	@mkdir -p $(BUILD)/junit
	$(GEN_PY) tests/tools/test_ctl_generators.py --junit $(BUILD)/junit/ctl-generators.xml
TEST_TARGETS += test-ctl-generators
