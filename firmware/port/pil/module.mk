# firmware/port/pil: processor-in-the-loop (docs/pil.md, issue 17 points 4-5).
#   $(BUILD)/cortex-m/scara-fc-pil.elf: the bus node's tick (firmware/node) and the control core
#   as a serial step server on the emulated Cortex-M4 (qemu-system-arm -M mps2-an386, UART0),
#   linked with the bus library's portable half (libbus.a); the host side is
#   firmware/port/posix/pil_link.c, linked into scara-fc (--pil CMD).
PIL_IMAGE := $(BUILD)/cortex-m/scara-fc-pil.elf
PIL_TARGET_OBJS := $(BUILD)/cortex-m/pil/pil_target.o $(BUILD)/cortex-m/port-qemu/startup.o \
                   $(BUILD)/cortex-m/port-qemu/semihost.o $(NODE_CROSS_OBJS)
$(BUILD)/cortex-m/pil/pil_target.o: firmware/port/pil/pil_target.c firmware/port/pil/pil_proto.h \
    | deps $(BUILD)/cortex-m/libcore.a $(BUILD)/cortex-m/libbus.a
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(CROSS_INC) -Ifirmware/node $(BUS_CPPFLAGS) -Ifirmware/port/pil \
	  -DPORT_CPU_HZ=25000000U -c $< -o $@
$(PIL_IMAGE): $(PIL_TARGET_OBJS) $(BUILD)/cortex-m/libcore.a $(BUILD)/cortex-m/libbus.a
	$(ARM_CC) $(CROSS_LDFLAGS) -T mps2-an386.ld -Wl,-Map=$@.map -o $@ $(PIL_TARGET_OBJS) \
	  $(BUILD)/cortex-m/libcore.a $(BUILD)/cortex-m/libbus.a
-include $(BUILD)/cortex-m/pil/pil_target.d
.PHONY: pil-image
pil-image: $(PIL_IMAGE) ## the PIL target image (docs/pil.md)

# the binaries a PIL session runs (hil/run with controller.target = "pil")
PIL_DEPS := $(PIL_IMAGE) $(BUILD)/bin/scara-sil $(BUILD)/bin/scara-fc $(BUILD)/bin/scara-plant
PIL_SCENARIO ?= hil/scenarios/pil/C.toml
PIL_OUT ?= $(BUILD)/pil-session

.PHONY: pil test-pil bench-pil
pil: deps ## processor-in-the-loop: a session on disk C, ILC on, the core on the emulated Cortex-M4 (PIL_SCENARIO=, PIL_OUT=; docs/pil.md)
	@$(MAKE) --no-print-directory gen && $(MAKE) --no-print-directory $(PIL_DEPS)
	hil/run $(PIL_SCENARIO) --build $(BUILD) --no-build --out $(PIL_OUT) --force
	@$(PY) -c "import json,sys; s=json.load(open('$(PIL_OUT)/pil.json')); \
	  print('PIL: %d steps, %.1f s simulated in %.1f s wall (%.3fx real time); instructions per tick: ' \
	  % (s['steps'], s['simulated_s'], s['wall_s'], s['real_time_factor']) + ', '.join('%s worst %d p99 %d' \
	  % (k, r['worst'], r['p99']) for k, r in s['instructions'].items()))"

test-pil: deps ## PIL vs in process: a short session on disk C with the ILC, telemetry content hashes equal bit for bit (~2 min)
	@$(MAKE) --no-print-directory gen && $(MAKE) --no-print-directory $(PIL_DEPS)
	$(PY) tests/pil/test_pil.py --build $(BUILD)

bench-pil: deps ## the PIL's instruction counts per tick (worst, p99, per phase, ILC active) and speed against real time (figures)
	@$(MAKE) --no-print-directory gen && $(MAKE) --no-print-directory $(PIL_DEPS)
	$(PY) tests/pil/bench_pil.py --build $(BUILD)
BENCH_TARGETS += bench-pil
