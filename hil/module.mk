# hil/: the LCM types, the HIL's test and debugging programs, the plant as a bus node and the
# software-in-the-loop program.  The bus itself (DBC, codec, E2E, transports, bus log, fault
# injection) is the library in hil/bus/ (hil/bus/module.mk, docs/bus-library.md); the real-time
# helpers are hil/rt/ (hil/rt/module.mk).  See docs/bus.md.
#
#   $(BUILD)/gen/lcm/scara_*.[ch]      LCM types (C), $(BUILD)/gen/py/scara/ (Python)
#   $(BUILD)/host/libhil.a             the LCM types, compiled
#   $(BUILD)/host/hil/canpeer          send/receive/probe frames on any transport (tests, debugging)
#   $(BUILD)/host/hil/codec_helper     drives the generated codec from stdin (cantools cross-check)

LCM_GEN ?= lcm-gen

# LCM types: C for the processes, Python for the analysis
HIL_LCM_TYPES := $(sort $(wildcard hil/lcm/*.lcm))
HIL_LCM_C := $(patsubst hil/lcm/%.lcm,$(BUILD)/gen/lcm/scara_%.c,$(HIL_LCM_TYPES))
HIL_LCM_H := $(HIL_LCM_C:.c=.h)
HIL_LCM_PY_STAMP := $(BUILD)/gen/py/.stamp
$(BUILD)/gen/lcm/scara_%.c $(BUILD)/gen/lcm/scara_%.h &: hil/lcm/%.lcm
	@mkdir -p $(BUILD)/gen/lcm
	$(LCM_GEN) -c --c-cpath $(BUILD)/gen/lcm --c-hpath $(BUILD)/gen/lcm $<
$(HIL_LCM_PY_STAMP): $(HIL_LCM_TYPES)
	@mkdir -p $(BUILD)/gen/py
	$(LCM_GEN) -p --ppath $(BUILD)/gen/py $(HIL_LCM_TYPES)
	touch $@

# the C programs of hil/ and tests/hil/: the bus library's headers (hil/bus/module.mk, read
# before this file), the real-time helpers, the LCM types, the core's and the generated headers
HIL_CFLAGS := -std=gnu11 $(WARN) -O2 -g $(BUS_CPPFLAGS) -Ihil/rt -I$(BUILD)/gen -I$(BUILD)/gen/lcm \
              -Ifirmware/core -MMD -MP
HIL_OBJS := $(patsubst $(BUILD)/gen/lcm/%.c,$(BUILD)/host/gen/lcm/%.o,$(HIL_LCM_C))
# lcm-gen's C is not written for -Wconversion
$(BUILD)/host/gen/lcm/%.o: $(BUILD)/gen/lcm/%.c $(HIL_LCM_H)
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -Wno-conversion -Wno-unused-parameter -c $< -o $@
$(BUILD)/host/libhil.a: $(HIL_OBJS)
	rm -f $@ && ar rcs $@ $^
# what a host program of the HIL links: real time, the bus library (with the LCM types), the core
HIL_LIB_FILES := $(BUILD)/host/libhilrt.a $(BUS_HOST_LIBS) $(BUILD)/host/libcore.a
HIL_LIBS := $(HIL_LIB_FILES) -llcm -lpthread

# test and debugging programs (sources in tests/hil/)
$(BUILD)/host/tests/hil/%.o: tests/hil/%.c $(HIL_LCM_H) $(BUS_GEN_CODEC)
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -c $< -o $@
$(BUILD)/host/hil/canpeer: $(BUILD)/host/tests/hil/canpeer.o $(HIL_LIB_FILES)
	@mkdir -p $(@D)
	$(CC) -o $@ $< $(HIL_LIBS)
$(BUILD)/host/hil/codec_helper: $(BUILD)/host/tests/hil/codec_helper.o $(HIL_LIB_FILES)
	@mkdir -p $(@D)
	$(CC) -o $@ $< $(HIL_LIBS)
$(BUILD)/host/hil/candump_format_check: $(BUILD)/host/tests/hil/candump_format_check.o $(HIL_LIB_FILES)
	@mkdir -p $(@D)
	$(CC) -o $@ $< $(HIL_LIBS)
# the ILC correction a table file gives (tests/hil/test_ilc_session.py)
$(BUILD)/host/tests/hil/ilc_probe.o: tests/hil/ilc_probe.c $(CORE_GEN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -Ifirmware/port/posix -c $< -o $@
$(BUILD)/host/hil/ilc_probe: $(BUILD)/host/tests/hil/ilc_probe.o $(BUILD)/host/posix/firmware/port/posix/params_file.o $(BUILD)/host/libcore.a
	@mkdir -p $(@D)
	$(CC) -o $@ $^ -lm
-include $(HIL_OBJS:.o=.d) $(BUILD)/host/tests/hil/canpeer.d $(BUILD)/host/tests/hil/codec_helper.d \
         $(BUILD)/host/tests/hil/ilc_probe.d $(BUILD)/host/tests/hil/candump_format_check.d

HIL_TOOLS := $(BUILD)/host/hil/canpeer $(BUILD)/host/hil/codec_helper $(BUILD)/host/hil/ilc_probe \
             $(BUILD)/host/hil/candump_format_check
ALL_TARGETS += $(BUILD)/host/libhil.a $(HIL_TOOLS) $(HIL_LCM_PY_STAMP)

# Python bus tests (tests/hil/test_*.py), run by a small stdlib harness that writes JUnit XML
.PHONY: test-bus
test-bus: $(HIL_TOOLS) $(HIL_LCM_PY_STAMP) $(BUILD)/bin/scara-fc $(BUILD)/bin/scara-plant $(BUILD)/bin/scara-sil
	@mkdir -p $(BUILD)/junit
	BUILD=$(BUILD) $(PY) tests/hil/run_tests.py --junit $(BUILD)/junit/hil-bus.xml tests/hil
TEST_TARGETS += test-bus
.SECONDARY: $(HIL_LCM_C) $(HIL_LCM_H)

# The plant as a bus node ($(BUILD)/bin/scara-plant, sim/plant_node.cc) and the
# software-in-the-loop program ($(BUILD)/bin/scara-sil: plant nodes + firmware in one process).
# (sim/module.mk is included after this file: its variables are spelled out here.)
NODE_CXXFLAGS := $(CXX_STD) $(WARN) -O2 -g -MMD -MP -Isim -I/usr/include/eigen3 $(BUS_CPPFLAGS) -Ihil/rt \
                 -I$(BUILD)/gen -I$(BUILD)/gen/lcm -Ifirmware/core
$(BUILD)/host/node/plant_node.o: sim/plant_node.cc $(HIL_LCM_H) $(BUS_GEN_CODEC)
	@mkdir -p $(@D)
	$(CXX) $(NODE_CXXFLAGS) -c $< -o $@
$(BUILD)/host/node/plant_node_sil.o: sim/plant_node.cc $(HIL_LCM_H) $(BUS_GEN_CODEC)
	@mkdir -p $(@D)
	$(CXX) $(NODE_CXXFLAGS) -DSCARA_SIL -c $< -o $@
$(BUILD)/host/node/sil_main.o: hil/sil/sil_main.c $(HIL_LCM_H) $(BUS_GEN_CODEC) $(CORE_GEN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -Ifirmware/port/posix -c $< -o $@
$(BUILD)/bin/scara-plant: $(BUILD)/host/node/plant_node.o $(BUILD)/sim/libplant.a $(HIL_LIB_FILES)
	@mkdir -p $(@D)
	$(CXX) -o $@ $< $(BUILD)/sim/libplant.a $(HIL_LIBS) -lmujoco -lm
$(BUILD)/bin/scara-sil: $(BUILD)/host/node/sil_main.o $(BUILD)/host/node/plant_node_sil.o \
                        $(FW_POSIX_OBJS) $(BUILD)/sim/libplant.a $(BUILD)/host/libnode.a $(HIL_LIB_FILES)
	@mkdir -p $(@D)
	$(CXX) -o $@ $(filter %.o,$^) $(BUILD)/sim/libplant.a $(BUILD)/host/libnode.a $(HIL_LIBS) \
	  -lmujoco -lm
-include $(BUILD)/host/node/plant_node.d $(BUILD)/host/node/plant_node_sil.d $(BUILD)/host/node/sil_main.d
ALL_TARGETS += $(BUILD)/bin/scara-plant $(BUILD)/bin/scara-sil

# Figures (not tests): the bus's share of a lockstep tick over the LCM tunnel (canpeer ping
# against a canpeer pong in another process, 5000 ticks, on a private port), and the bus load.
.PHONY: bench-bus
bench-bus: $(BUILD)/host/hil/canpeer
	@port=$$(( 20000 + RANDOM % 40000 )); url="lcm:udpm://239.255.76.67:$$port?ttl=0"; \
	  $(BUILD)/host/hil/canpeer pong "$$url" --count 0 >/dev/null 2>&1 & pid=$$!; sleep 0.5; \
	  $(BUILD)/host/hil/canpeer ping "$$url" --count 5000; rc=$$?; kill $$pid; wait $$pid 2>/dev/null; \
	  echo "load average: $$(cut -d' ' -f1-3 /proc/loadavg)"; exit $$rc
	@$(PY) tools/busload.py $(BUS_DBC) | tail -1
BENCH_TARGETS += bench-bus

# Lockstep speed (figures, not a test): simulated time / wall time in process (scara-sil on
# loopback) and over the LCM tunnel (two processes), with frames and wake-ups per tick and the
# machine's load (docs/bus.md). BENCH_HIL_ARGS e.g. "--runs 5 --bin before=DIR --bin after=DIR".
.PHONY: bench-hil-speed
bench-hil-speed: $(BUILD)/bin/scara-fc $(BUILD)/bin/scara-plant $(BUILD)/bin/scara-sil
	BUILD=$(BUILD) $(PY) tests/hil/bench_hil_speed.py $(BENCH_HIL_ARGS)
BENCH_TARGETS += bench-hil-speed
