# tools/rt: the real-time soak benchmark (docs/realtime.md).
#
#   make bench-rt-soak     a ~66 s real-time session at 1 kHz over the LCM tunnel (both processes
#                          SCHED_FIFO, memory locked, pinned to one CPU) with a CPU hog on every
#                          other CPU, then once without the hog; before each, rt-cyclic measures
#                          the machine's own wake-up latency (10 s).  Prints misses, jitter, the
#                          load and the CPU time the hypervisor took (steal).  BENCH_RT_ARGS: e.g.
#                          --only hog, --baseline-s 0, --out DIR.
RT_CYCLIC := $(BUILD)/bin/rt-cyclic
$(BUILD)/host/tools/rt/cyclic.o: tools/rt/cyclic.c
	@mkdir -p $(@D)
	$(CC) $(HIL_RT_CFLAGS) -c $< -o $@
$(RT_CYCLIC): $(BUILD)/host/tools/rt/cyclic.o $(BUILD)/host/libhilrt.a $(BUILD)/host/libbusio.a
	@mkdir -p $(@D)
	$(CC) -o $@ $< $(BUILD)/host/libhilrt.a $(BUILD)/host/libbusio.a -lpthread
-include $(BUILD)/host/tools/rt/cyclic.d

ALL_TARGETS += $(RT_CYCLIC)

.PHONY: bench-rt-soak
bench-rt-soak: deps $(RT_CYCLIC) $(BUILD)/bin/scara-fc $(BUILD)/bin/scara-plant
	PYTHONPATH=$(CURDIR) $(PY) tools/rt/bench_rt_soak.py --build $(BUILD) $(BENCH_RT_ARGS)
BENCH_TARGETS += bench-rt-soak
