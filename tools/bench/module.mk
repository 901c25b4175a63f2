# `make bench-fix`: instructions per call of each fixed-point function
#   - x86-64: valgrind callgrind on the host -O2 build;
#   - Cortex-M4 (Thumb-2): the same loops on the target build under qemu-system-arm -icount,
#     timed with SysTick (tools/bench/fixbench.py).
# Figures are recorded in docs/benchmarks-fix.md.
FIXBENCH := $(BUILD)/host/tools/bench/fixbench
FIXBENCH_M4 := $(BUILD)/cortex-m/tools/bench/fixbench-m4.elf
$(BUILD)/host/tools/bench/fixbench.o: tools/bench/fixbench.c
	@mkdir -p $(@D)
	$(CC) $(CORE_STD) $(WARN) $(CFG_host_CFLAGS) $(CPPFLAGS_COMMON) -c $< -o $@
$(FIXBENCH): $(BUILD)/host/tools/bench/fixbench.o $(BUILD)/host/libcore.a
	$(CC) -o $@ $^
$(BUILD)/cortex-m/tools/bench/fixbench.o: tools/bench/fixbench.c | deps $(BUILD)/cortex-m/libcore.a
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(CROSS_INC) -DFIXBENCH_TARGET -c $< -o $@
FIXBENCH_M4_OBJS := $(BUILD)/cortex-m/tools/bench/fixbench.o $(BUILD)/cortex-m/port-qemu/startup.o \
                    $(BUILD)/cortex-m/port-qemu/semihost.o
$(FIXBENCH_M4): $(FIXBENCH_M4_OBJS) $(BUILD)/cortex-m/libcore.a
	$(ARM_CC) $(CROSS_LDFLAGS) -T mps2-an386.ld -Wl,-Map=$@.map -o $@ $(FIXBENCH_M4_OBJS) \
	  $(BUILD)/cortex-m/libcore.a
-include $(BUILD)/host/tools/bench/fixbench.d $(BUILD)/cortex-m/tools/bench/fixbench.d

.PHONY: bench-fix
bench-fix: $(FIXBENCH) $(FIXBENCH_M4) | deps
	@$(PY) tools/bench/fixbench.py $(FIXBENCH) $(FIXBENCH_M4)
BENCH_TARGETS += bench-fix
ALL_TARGETS += $(FIXBENCH)

# `make bench-ctl-m4`: Cortex-M4 instructions per ctl_step (worst, median, p99 per phase) on the
# target build under qemu-system-arm -icount, timed by SysTick as bench-fix (one count = 40
# instructions); the sequence of tests/bench/bench_ctl.c; the ILC on the paper's table, the ILC
# off, and the ILC on the path index (tools/bench_ctl_m4.py).
BENCHCTL_M4 := $(foreach m,0 1 2,$(BUILD)/cortex-m/tests/bench/bench_ctl_m4_$(m).elf)
$(BUILD)/cortex-m/tests/bench/bench_ctl_m4_%.o: tests/bench/bench_ctl_m4.c | deps $(BUILD)/cortex-m/libcore.a
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(CROSS_INC) -Wno-conversion -Wno-double-promotion -DBENCH_MODE=$* -c $< -o $@
$(BUILD)/cortex-m/tests/bench/bench_ctl_m4_%.elf: $(BUILD)/cortex-m/tests/bench/bench_ctl_m4_%.o \
    $(BUILD)/cortex-m/port-qemu/startup.o $(BUILD)/cortex-m/port-qemu/semihost.o $(BUILD)/cortex-m/libcore.a
	$(ARM_CC) $(CROSS_LDFLAGS) -T mps2-an386.ld -Wl,-Map=$@.map -o $@ $(filter-out %.a,$^) \
	  $(BUILD)/cortex-m/libcore.a -lm

.PHONY: bench-ctl-m4
bench-ctl-m4: $(BENCHCTL_M4) | deps
	@$(PY) tools/bench_ctl_m4.py $(BENCHCTL_M4)
BENCH_TARGETS += bench-ctl-m4
