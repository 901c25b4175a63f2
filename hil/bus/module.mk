# hil/bus: the bus library (docs/bus-library.md, hil/bus/bus.h for the include tree): the DBC,
# the codec generated from it, E2E, the transports, the bus log and fault injection.  This file
# makes every output of the library:
#
#   $(BUILD)/gen/bus/canmsg.[ch]            codec generated from hil/bus/scara.dbc (tools/gen_codec.py)
#   $(BUILD)/gen/bus/canmsg_dispatch.[ch]   its by-index front end (tools, tests)
#   $(BUILD)/<cfg>/libbus.a                 the portable half: can_e2e.c + canmsg.c, compiled like
#                                           the core (CORE_STD, WARN, the configuration's flags), for
#                                           each core configuration (host, o0, asan)
#   $(BUILD)/cortex-m/libbus.a              the same for the Cortex-M4F targets (G474 port)
#   $(BUILD)/host/libbusio.a                the host half: transports (socketcan, lcm, loopback),
#                                           bus log, log writer, fault injection, canmsg_dispatch.c
#
# A program on the host links libbusio.a, then $(BUILD)/host/libhil.a (the LCM types the tunnel
# and the logs write), then libbus.a: BUS_HOST_LIBS.  Compile with BUS_CPPFLAGS to include the
# library's headers.  (Fragments read before this one, e.g. firmware/port/posix, spell the
# paths out: their prerequisite lists are expanded when they are read.)
GEN_PY ?= python3
BUS_DBC := hil/bus/scara.dbc
BUS_GEN := $(BUILD)/gen/bus
BUS_GEN_CODEC := $(BUS_GEN)/canmsg.h $(BUS_GEN)/canmsg.c \
                 $(BUS_GEN)/canmsg_dispatch.h $(BUS_GEN)/canmsg_dispatch.c
BUS_CPPFLAGS := -Ihil/bus -I$(BUS_GEN)
GEN_HDRS += $(BUS_GEN_CODEC)

$(BUS_GEN_CODEC) &: $(BUS_DBC) tools/gen_codec.py
	@mkdir -p $(BUS_GEN)
	$(GEN_PY) tools/gen_codec.py $(BUS_DBC) --out-dir $(BUS_GEN)
	@touch $(BUS_GEN_CODEC)

# the portable half, once per core configuration
define bus_cfg
BUS_OBJS_$(1) := $(BUILD)/$(1)/bus/can_e2e.o $(BUILD)/$(1)/bus/canmsg.o
$(BUILD)/$(1)/bus/can_e2e.o: hil/bus/can_e2e.c $(BUS_GEN_CODEC)
	@mkdir -p $$(@D)
	$$(CC) $$(CORE_STD) $$(WARN) $$(CFG_$(1)_CFLAGS) $(BUS_CPPFLAGS) -MMD -MP -c $$< -o $$@
$(BUILD)/$(1)/bus/canmsg.o: $(BUS_GEN)/canmsg.c $(BUS_GEN_CODEC)
	@mkdir -p $$(@D)
	$$(CC) $$(CORE_STD) $$(WARN) $$(CFG_$(1)_CFLAGS) $(BUS_CPPFLAGS) -MMD -MP -c $$< -o $$@
$(BUILD)/$(1)/libbus.a: $$(BUS_OBJS_$(1))
	@mkdir -p $$(@D)
	rm -f $$@ && ar rcs $$@ $$^
-include $$(BUS_OBJS_$(1):.o=.d)
endef
$(foreach c,$(CORE_CFGS),$(eval $(call bus_cfg,$(c))))

# the portable half for the Cortex-M4F targets (mk/cross.mk, read later, defines ARM_CC,
# CROSS_CFLAGS: used in the recipes only)
BUS_CROSS_OBJS := $(BUILD)/cortex-m/bus/can_e2e.o $(BUILD)/cortex-m/bus/canmsg.o
$(BUILD)/cortex-m/bus/can_e2e.o: hil/bus/can_e2e.c $(BUS_GEN_CODEC) | deps
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(BUS_CPPFLAGS) -c $< -o $@
$(BUILD)/cortex-m/bus/canmsg.o: $(BUS_GEN)/canmsg.c $(BUS_GEN_CODEC) | deps
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(BUS_CPPFLAGS) -c $< -o $@
$(BUILD)/cortex-m/libbus.a: $(BUS_CROSS_OBJS)
	rm -f $@ && $(ARM_AR) rcs $@ $^
-include $(BUS_CROSS_OBJS:.o=.d)

# the host half (POSIX, heap, threads; the LCM types come from hil/module.mk's libhil.a)
BUS_IO_SRCS := $(filter-out hil/bus/can_e2e.c,$(sort $(wildcard hil/bus/*.c)))
BUS_IO_CFLAGS := -std=gnu11 $(WARN) -O2 -g $(BUS_CPPFLAGS) -I$(BUILD)/gen/lcm -MMD -MP
BUS_IO_OBJS := $(patsubst hil/bus/%.c,$(BUILD)/host/busio/%.o,$(BUS_IO_SRCS)) \
               $(BUILD)/host/busio/canmsg_dispatch.o
$(filter-out %/canmsg_dispatch.o,$(BUS_IO_OBJS)): $(BUILD)/host/busio/%.o: hil/bus/%.c $(BUS_GEN_CODEC) \
                                                  $(BUILD)/gen/lcm/scara_can_burst_t.h
	@mkdir -p $(@D)
	$(CC) $(BUS_IO_CFLAGS) -c $< -o $@
$(BUILD)/host/busio/canmsg_dispatch.o: $(BUS_GEN)/canmsg_dispatch.c $(BUS_GEN_CODEC)
	@mkdir -p $(@D)
	$(CC) $(BUS_IO_CFLAGS) -c $< -o $@
$(BUILD)/host/libbusio.a: $(BUS_IO_OBJS)
	rm -f $@ && ar rcs $@ $^
-include $(BUS_IO_OBJS:.o=.d)

BUS_HOST_LIBS := $(BUILD)/host/libbusio.a $(BUILD)/host/libhil.a $(BUILD)/host/libbus.a
ALL_TARGETS += $(BUILD)/host/libbus.a $(BUILD)/host/libbusio.a

# the portable half is linted and checked with the core's rules (mk/lint.mk)
LINT_SRCS += hil/bus/can_e2e.c
LINT_HDRS += hil/bus/can_e2e.h
$(BUILD)/lint/hil/bus/can_e2e.c.tidy: LINT_CPPFLAGS += $(BUS_CPPFLAGS)
$(BUILD)/lint/hil/bus/can_e2e.c.cppcheck: CPPCHECK_FLAGS += $(BUS_CPPFLAGS)
LINT_EXTRA_STAMPS += $(BUILD)/lint/bus-source.ok
$(BUILD)/lint/bus-source.ok: hil/bus/can_e2e.c hil/bus/can_e2e.h $(BUS_GEN)/canmsg.c $(BUS_GEN)/canmsg.h \
                             $(BUS_OBJS_host) tools/cross/check_core_source.py | deps
	@mkdir -p $(@D)
	@$(PY) tools/cross/check_core_source.py --include-dir hil/bus $(BUS_GEN) \
	  --src hil/bus/can_e2e.c hil/bus/can_e2e.h $(BUS_GEN)/canmsg.c $(BUS_GEN)/canmsg.h \
	  --obj $(BUS_OBJS_host)
	@touch $@

# the schedule's bus load from the DBC (fails above 60 %), and the frame table of docs/bus.md
.PHONY: test-busload bus-docs
test-busload:
	@mkdir -p $(BUILD)/junit
	$(PY) tools/busload.py $(BUS_DBC) --limit 60 --check-doc docs/bus.md --junit $(BUILD)/junit/busload.xml
bus-docs:
	$(PY) tools/busload.py $(BUS_DBC) --update-doc docs/bus.md
TEST_TARGETS += test-busload
