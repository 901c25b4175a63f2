# `make bench-fix`: instructions per call of each fixed-point function (valgrind callgrind on the
# host -O2 build); figures recorded in docs/benchmarks-fix.md.
FIXBENCH := $(BUILD)/host/tools/bench/fixbench
$(BUILD)/host/tools/bench/fixbench.o: tools/bench/fixbench.c
	@mkdir -p $(@D)
	$(CC) $(CORE_STD) $(WARN) $(CFG_host_CFLAGS) $(CPPFLAGS_COMMON) -c $< -o $@
$(FIXBENCH): $(BUILD)/host/tools/bench/fixbench.o $(BUILD)/host/libcore.a
	$(CC) -o $@ $^
-include $(BUILD)/host/tools/bench/fixbench.d

.PHONY: bench-fix
bench-fix: $(FIXBENCH) | deps
	@$(PY) tools/bench/fixbench.py $(FIXBENCH)
BENCH_TARGETS += bench-fix
ALL_TARGETS += $(FIXBENCH)
