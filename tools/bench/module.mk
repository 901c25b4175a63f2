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
