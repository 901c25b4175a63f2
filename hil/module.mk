# hil/: the bus (DBC → generated codec, LCM types), the transports, and their tests.
# See docs/bus.md.
#
#   $(BUILD)/gen/canmsg.[ch]           codec generated from hil/scara.dbc (part of libcore.a)
#   $(BUILD)/gen/canmsg_dispatch.[ch]  by-index front end for tools/tests (in libhil.a)
#   $(BUILD)/gen/lcm/scara_*.[ch]      LCM types (C), $(BUILD)/gen/py/scara/ (Python)
#   $(BUILD)/host/libhil.a             transports (socketcan, lcm, loopback) + the above
#   $(BUILD)/host/hil/canpeer          send/receive/probe frames on any transport (tests, debugging)
#   $(BUILD)/host/hil/codec_helper     drives the generated codec from stdin (cantools cross-check)

GEN_PY ?= python3
LCM_GEN ?= lcm-gen
HIL_DBC := hil/scara.dbc
HIL_GEN_CODEC := $(BUILD)/gen/canmsg.h $(BUILD)/gen/canmsg.c \
                 $(BUILD)/gen/canmsg_dispatch.h $(BUILD)/gen/canmsg_dispatch.c

$(HIL_GEN_CODEC) &: $(HIL_DBC) tools/gen_codec.py
	@mkdir -p $(BUILD)/gen
	$(GEN_PY) tools/gen_codec.py $(HIL_DBC) --out-dir $(BUILD)/gen
	@touch $(HIL_GEN_CODEC)

CORE_GEN_SRCS += $(BUILD)/gen/canmsg.c
CORE_GEN_HDRS += $(BUILD)/gen/canmsg.h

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

HIL_CFLAGS := -std=gnu11 $(WARN) -O2 -g -Ihil/transport -I$(BUILD)/gen -I$(BUILD)/gen/lcm \
              -Ifirmware/core -MMD -MP
HIL_SRCS := $(sort $(wildcard hil/transport/*.c))
HIL_OBJS := $(patsubst %.c,$(BUILD)/host/%.o,$(HIL_SRCS)) \
            $(patsubst $(BUILD)/gen/lcm/%.c,$(BUILD)/host/gen/lcm/%.o,$(HIL_LCM_C)) \
            $(BUILD)/host/gen/canmsg_dispatch.o
$(BUILD)/host/hil/%.o: hil/%.c $(HIL_LCM_H) $(HIL_GEN_CODEC)
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -c $< -o $@
# lcm-gen's C is not written for -Wconversion
$(BUILD)/host/gen/lcm/%.o: $(BUILD)/gen/lcm/%.c $(HIL_LCM_H)
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -Wno-conversion -Wno-unused-parameter -c $< -o $@
$(BUILD)/host/gen/canmsg_dispatch.o: $(BUILD)/gen/canmsg_dispatch.c $(HIL_GEN_CODEC)
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -c $< -o $@
$(BUILD)/host/libhil.a: $(HIL_OBJS)
	rm -f $@ && ar rcs $@ $^
HIL_LIBS := $(BUILD)/host/libhil.a $(BUILD)/host/libcore.a -llcm -lpthread

# test and debugging programs (sources in tests/hil/)
$(BUILD)/host/tests/hil/%.o: tests/hil/%.c $(HIL_LCM_H) $(HIL_GEN_CODEC)
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -c $< -o $@
$(BUILD)/host/hil/canpeer: $(BUILD)/host/tests/hil/canpeer.o $(BUILD)/host/libhil.a $(BUILD)/host/libcore.a
	$(CC) -o $@ $< $(HIL_LIBS)
$(BUILD)/host/hil/codec_helper: $(BUILD)/host/tests/hil/codec_helper.o $(BUILD)/host/libhil.a $(BUILD)/host/libcore.a
	$(CC) -o $@ $< $(HIL_LIBS)
$(BUILD)/host/hil/candump_format_check: $(BUILD)/host/tests/hil/candump_format_check.o $(BUILD)/host/libhil.a $(BUILD)/host/libcore.a
	$(CC) -o $@ $< $(HIL_LIBS)
# the ILC correction a table file gives (tests/hil/test_ilc_session.py)
$(BUILD)/host/tests/hil/ilc_probe.o: tests/hil/ilc_probe.c $(CORE_GEN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -Ifirmware/port/posix -c $< -o $@
$(BUILD)/host/hil/ilc_probe: $(BUILD)/host/tests/hil/ilc_probe.o $(BUILD)/host/posix/firmware/port/posix/params_file.o $(BUILD)/host/libcore.a
	$(CC) -o $@ $^ -lm
-include $(HIL_OBJS:.o=.d) $(BUILD)/host/tests/hil/canpeer.d $(BUILD)/host/tests/hil/codec_helper.d \
         $(BUILD)/host/tests/hil/ilc_probe.d $(BUILD)/host/tests/hil/candump_format_check.d

HIL_TOOLS := $(BUILD)/host/hil/canpeer $(BUILD)/host/hil/codec_helper $(BUILD)/host/hil/ilc_probe \
             $(BUILD)/host/hil/candump_format_check
ALL_TARGETS += $(BUILD)/host/libhil.a $(HIL_TOOLS) $(HIL_LCM_PY_STAMP)

# Python bus tests (tests/hil/test_*.py), run by a small stdlib harness that writes JUnit XML
.PHONY: test-bus test-busload bus-docs
test-bus: $(HIL_TOOLS) $(HIL_LCM_PY_STAMP) $(BUILD)/bin/scara-fc $(BUILD)/bin/scara-plant $(BUILD)/bin/scara-sil
	@mkdir -p $(BUILD)/junit
	BUILD=$(BUILD) $(PY) tests/hil/run_tests.py --junit $(BUILD)/junit/hil-bus.xml tests/hil
# the schedule's bus load from the DBC (fails above 60 %)
test-busload:
	@mkdir -p $(BUILD)/junit
	$(PY) tools/busload.py $(HIL_DBC) --limit 60 --check-doc docs/bus.md --junit $(BUILD)/junit/busload.xml
# regenerate the frame table in docs/bus.md from the DBC
bus-docs:
	$(PY) tools/busload.py $(HIL_DBC) --update-doc docs/bus.md
TEST_TARGETS += test-busload test-bus
.SECONDARY: $(HIL_LCM_C) $(HIL_LCM_H)

# The plant as a bus node ($(BUILD)/bin/scara-plant, sim/plant_node.cc) and the
# software-in-the-loop program ($(BUILD)/bin/scara-sil: plant nodes + firmware in one process).
# (sim/module.mk is included after this file: its variables are spelled out here.)
NODE_CXXFLAGS := $(CXX_STD) $(WARN) -O2 -g -MMD -MP -Isim -I/usr/include/eigen3 -Ihil/transport \
                 -I$(BUILD)/gen -I$(BUILD)/gen/lcm -Ifirmware/core
$(BUILD)/host/node/plant_node.o: sim/plant_node.cc $(HIL_LCM_H) $(HIL_GEN_CODEC)
	@mkdir -p $(@D)
	$(CXX) $(NODE_CXXFLAGS) -c $< -o $@
$(BUILD)/host/node/plant_node_sil.o: sim/plant_node.cc $(HIL_LCM_H) $(HIL_GEN_CODEC)
	@mkdir -p $(@D)
	$(CXX) $(NODE_CXXFLAGS) -DSCARA_SIL -c $< -o $@
$(BUILD)/host/node/sil_main.o: hil/sil/sil_main.c $(HIL_LCM_H) $(HIL_GEN_CODEC) $(CORE_GEN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -Ifirmware/port/posix -c $< -o $@
$(BUILD)/bin/scara-plant: $(BUILD)/host/node/plant_node.o $(BUILD)/sim/libplant.a $(BUILD)/host/libhil.a $(BUILD)/host/libcore.a
	@mkdir -p $(@D)
	$(CXX) -o $@ $< $(BUILD)/sim/libplant.a $(HIL_LIBS) -lmujoco -lm
$(BUILD)/bin/scara-sil: $(BUILD)/host/node/sil_main.o $(BUILD)/host/node/plant_node_sil.o \
                        $(FW_POSIX_OBJS) $(BUILD)/sim/libplant.a $(BUILD)/host/libhil.a \
                        $(BUILD)/host/libnode.a $(BUILD)/host/libcore.a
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
	@$(PY) tools/busload.py $(HIL_DBC) | tail -1
BENCH_TARGETS += bench-bus

# Lockstep speed (figures, not a test): simulated time / wall time in process (scara-sil on
# loopback) and over the LCM tunnel (two processes), with frames and wake-ups per tick and the
# machine's load (docs/bus.md). BENCH_HIL_ARGS e.g. "--runs 5 --bin before=DIR --bin after=DIR".
.PHONY: bench-hil-speed
bench-hil-speed: $(BUILD)/bin/scara-fc $(BUILD)/bin/scara-plant $(BUILD)/bin/scara-sil
	BUILD=$(BUILD) $(PY) tests/hil/bench_hil_speed.py $(BENCH_HIL_ARGS)
BENCH_TARGETS += bench-hil-speed
