# tests/fuzz: libFuzzer harnesses (clang-14, -fsanitize=fuzzer,address,undefined) for every parser
# that reads outside data; docs/fuzzing.md has the contracts, the corpora and the measured runs.
#
#   make fuzz                  every harness for FUZZ_SECONDS (60) each, one after the other;
#                              prints execs and libFuzzer's coverage (cov, ft) per harness.
#                              FUZZ_TARGETS=can ilc ... runs only those; FUZZ_ARGS adds libFuzzer
#                              options (e.g. -runs=10000000).  New inputs go to
#                              $(BUILD)/fuzz/corpus/<name>/ (the committed seeds are read, not
#                              written); a crash leaves $(BUILD)/fuzz/crash-<name>-*.
#   make test-fuzz-replay      (in `make test`) every harness once over its committed corpus
#                              (tests/fuzz/corpus/<name>/, -runs=0) and the scenario loader under
#                              Hypothesis (tests/fuzz/test_scenario_fuzz.py), JUnit in
#                              $(BUILD)/junit/fuzz.xml
#   $(BUILD)/fuzz/fuzz_<name>  a harness: run it as any libFuzzer binary
FUZZ_CC := clang-14
FUZZ_CXX := clang++-14
FUZZ_SECONDS ?= 60
FUZZ_ARGS ?=
FUZZ_NAMES := can params ilc burst plantcfg workpiece
FUZZ_TARGETS ?= $(FUZZ_NAMES)
FUZZ_DIR := $(BUILD)/fuzz
# coverage instrumentation on the code under test (-fsanitize=fuzzer-no-link), the libFuzzer
# driver only on the harness link; no -Werror: these are clang's warnings, not the project's gcc
FUZZ_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
FUZZ_COV := -fsanitize=fuzzer-no-link $(FUZZ_SAN)
FUZZ_CFLAGS := -std=gnu11 -O1 -g $(FUZZ_COV) -Ifirmware/core -Ifirmware/port/posix \
               $(BUS_CPPFLAGS) -Ihil/rt -I$(BUILD)/gen -I$(BUILD)/gen/lcm -MMD -MP
FUZZ_CXXFLAGS := $(CXX_STD) -O1 -g $(FUZZ_COV) -Isim -Itests/fuzz -I/usr/include/eigen3 \
                 -DPLANT_MODEL_DIR='"$(CURDIR)/sim/models"' -MMD -MP
FUZZ_GEN_DEPS := $(CORE_GEN_HDRS) $(HIL_LCM_H) $(BUS_GEN_CODEC)

# the code under test, instrumented: the firmware core (with the generated parameter table), the
# bus library's portable half (E2E, the generated codec and its by-index front end), the posix
# port's file layers, the bus library's host half (but transport_lcm.c, which fuzz_burst.c
# includes) with the real-time helpers and the LCM types, the plant library
# (mk/core.mk, read after the fragments, sets CORE_SRCS: the same wildcard here; the generated
# headers are made first by `make gen`, as `make all` does, since fragments read after this one
# may still add to CORE_GEN_HDRS)
FUZZ_CORE_C := $(sort $(wildcard firmware/core/*.c)) $(CORE_GEN_SRCS) \
               hil/bus/can_e2e.c $(BUS_GEN)/canmsg.c $(BUS_GEN)/canmsg_dispatch.c \
               firmware/port/posix/params_file.c firmware/port/posix/ilc_file.c
FUZZ_HIL_C := $(filter-out hil/bus/transport_lcm.c,$(BUS_IO_SRCS)) $(HIL_RT_SRCS) $(HIL_LCM_C)
fuzz_obj = $(patsubst %,$(FUZZ_DIR)/obj/%.o,$(subst $(BUILD)/,,$(1)))
FUZZ_CORE_OBJS := $(call fuzz_obj,$(FUZZ_CORE_C))
FUZZ_HIL_OBJS := $(call fuzz_obj,$(FUZZ_HIL_C))
FUZZ_PLANT_OBJS := $(call fuzz_obj,$(PLANT_SRCS) tests/fuzz/fuzz_util.cc)

$(FUZZ_DIR)/obj/gen/%.c.o: $(BUILD)/gen/%.c $(FUZZ_GEN_DEPS) | deps deps-fuzz
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -w -c $< -o $@
$(FUZZ_DIR)/obj/%.c.o: %.c $(FUZZ_GEN_DEPS) | deps deps-fuzz
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -c $< -o $@
$(FUZZ_DIR)/obj/%.cc.o: %.cc | deps deps-fuzz
	@mkdir -p $(@D)
	$(FUZZ_CXX) $(FUZZ_CXXFLAGS) -c $< -o $@

FUZZ_LINK := -fsanitize=fuzzer $(FUZZ_SAN)
$(FUZZ_DIR)/fuzz_can: $(call fuzz_obj,tests/fuzz/fuzz_can.c) $(FUZZ_CORE_OBJS)
	$(FUZZ_CC) $(FUZZ_LINK) -o $@ $^ -lm
$(FUZZ_DIR)/fuzz_params: $(call fuzz_obj,tests/fuzz/fuzz_params.c) $(FUZZ_CORE_OBJS)
	$(FUZZ_CC) $(FUZZ_LINK) -o $@ $^ -lm
$(FUZZ_DIR)/fuzz_ilc: $(call fuzz_obj,tests/fuzz/fuzz_ilc.c) $(FUZZ_CORE_OBJS)
	$(FUZZ_CC) $(FUZZ_LINK) -o $@ $^ -lm
$(FUZZ_DIR)/fuzz_burst: $(call fuzz_obj,tests/fuzz/fuzz_burst.c) $(FUZZ_HIL_OBJS) $(FUZZ_CORE_OBJS)
	$(FUZZ_CC) $(FUZZ_LINK) -o $@ $^ -llcm -lpthread -lm
$(FUZZ_DIR)/fuzz_plantcfg: $(call fuzz_obj,tests/fuzz/fuzz_plantcfg.cc) $(FUZZ_PLANT_OBJS)
	$(FUZZ_CXX) $(FUZZ_LINK) -o $@ $^ $(PLANT_LDLIBS)
$(FUZZ_DIR)/fuzz_workpiece: $(call fuzz_obj,tests/fuzz/fuzz_workpiece.cc) $(FUZZ_PLANT_OBJS)
	$(FUZZ_CXX) $(FUZZ_LINK) -o $@ $^ $(PLANT_LDLIBS)
FUZZ_BINS := $(patsubst %,$(FUZZ_DIR)/fuzz_%,$(FUZZ_NAMES))
-include $(patsubst %.o,%.d,$(FUZZ_CORE_OBJS) $(FUZZ_HIL_OBJS) $(FUZZ_PLANT_OBJS)) \
         $(patsubst %,$(FUZZ_DIR)/obj/tests/fuzz/fuzz_%.c.d,can params ilc burst) \
         $(patsubst %,$(FUZZ_DIR)/obj/tests/fuzz/fuzz_%.cc.d,plantcfg workpiece)

# clang and its libFuzzer runtime: deps-fuzz (mk/deps.mk, tools/deps/debian-fuzz.txt)
.PHONY: fuzz fuzz-build test-fuzz-replay
fuzz-build: deps deps-fuzz
	@$(MAKE) --no-print-directory gen && $(MAKE) --no-print-directory $(FUZZ_BINS)
fuzz: deps deps-fuzz
	@$(MAKE) --no-print-directory gen && \
	  $(MAKE) --no-print-directory $(patsubst %,$(FUZZ_DIR)/fuzz_%,$(FUZZ_TARGETS))
	@bash tests/fuzz/run_fuzz.sh --build $(BUILD) --seconds $(FUZZ_SECONDS) \
	  $(if $(FUZZ_ARGS),--args "$(FUZZ_ARGS)") $(FUZZ_TARGETS)
test-fuzz-replay: fuzz-build
	@mkdir -p $(BUILD)/junit
	FUZZ_BUILD=$(BUILD) PYTHONPATH=$(CURDIR) $(PY) -m pytest -q -p no:cacheprovider tests/fuzz \
	  --junitxml=$(BUILD)/junit/fuzz.xml
TEST_TARGETS += test-fuzz-replay
