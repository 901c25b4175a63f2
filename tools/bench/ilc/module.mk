# ILC (firmware/core/ilc*.c): the persistence test's extra object, and `make bench-ilc`, which
# prints the figures of docs/ilc.md (λ comparison, store capacity, instructions per tick by
# valgrind callgrind, Cortex-M4 code size and RAM).

# tests/unit/test_ilc_persist.c also tests the POSIX file layer (firmware/port/posix/ilc_file.c)
define ilc_unit_cfg
$(BUILD)/$(1)/ilc/ilc_file.o: firmware/port/posix/ilc_file.c
	@mkdir -p $$(@D)
	$$(CC) -std=c11 $$(WARN) $$(CFG_$(1)_CFLAGS) $$(CPPFLAGS_COMMON) -Ifirmware/port/posix -c $$< -o $$@
$(BUILD)/$(1)/tests/test_ilc_persist: $(BUILD)/$(1)/ilc/ilc_file.o
$(BUILD)/$(1)/tests/unit/test_ilc_persist.o: TEST_CPPFLAGS += -Ifirmware/port/posix
$(BUILD)/$(1)/tests/test_ilc_path: $(BUILD)/$(1)/ilc/ilc_file.o
$(BUILD)/$(1)/tests/unit/test_ilc_path.o: TEST_CPPFLAGS += -Ifirmware/port/posix
-include $(BUILD)/$(1)/ilc/ilc_file.d
endef
$(foreach c,host asan o0,$(eval $(call ilc_unit_cfg,$(c))))
TEST_ilc_persist_EXTRA := ilc/ilc_file.o
TEST_ilc_path_EXTRA := ilc/ilc_file.o

BENCH_ILC := $(BUILD)/host/bench/bench_ilc
$(BUILD)/host/bench/bench_ilc.o: tools/bench/ilc/bench_ilc.c
	@mkdir -p $(@D)
	$(CC) -std=c11 $(WARN) -Wno-conversion $(CFG_host_CFLAGS) $(CPPFLAGS_COMMON) -Itests/support -Itests/ref -c $< -o $@
$(BENCH_ILC): $(BUILD)/host/bench/bench_ilc.o $(BUILD)/host/tests/ref/ilc_dense.o $(BUILD)/host/libcore.a
	$(CXX) -o $@ $^ -lm
-include $(BUILD)/host/bench/bench_ilc.d

# Cortex-M4 code size of the ILC alone (the same flags as the core's cross build)
ILC_M4_FLAGS := -mcpu=cortex-m4 -mthumb -mfloat-abi=soft -O2 -ffunction-sections $(CORE_STD) $(WARN) -Ifirmware/core

.PHONY: bench-ilc
bench-ilc: $(BENCH_ILC)
	@echo "== bench-ilc: lambda"; $(BENCH_ILC) lambda
	@echo; echo "== bench-ilc: capacity"; $(BENCH_ILC) capacity
	@echo; echo "== bench-ilc: instructions (valgrind callgrind, x86-64 -O2 -g)"
	@cg=$(BUILD)/host/bench/ilc.callgrind; n=20000; \
	  valgrind --tool=callgrind --toggle-collect=bench_tick --callgrind-out-file=$$cg.step \
	    $(BENCH_ILC) ticks $$n >/dev/null 2>&1 && \
	  ir=$$(callgrind_annotate $$cg.step 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",","",$$1); print $$1}'); \
	  echo "ilc_step (lookup + update, learning, table learned): $$ir Ir / $$n ticks = $$((ir / n)) Ir per tick"; \
	  lead=$$(awk -F, '$$1 == "ilc_lead" {print $$7}' firmware/params/params.csv); \
	  qf=$$(awk -F, '$$1 == "ilc_qf_len" {print $$7}' firmware/params/params.csv); \
	  valgrind --tool=callgrind --toggle-collect=bench_tick --callgrind-out-file=$$cg.front \
	    $(BENCH_ILC) ticks $$n $$lead $$qf >/dev/null 2>&1 && \
	  ir=$$(callgrind_annotate $$cg.front 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",","",$$1); print $$1}'); \
	  echo "ilc_step with the default learner (params.csv: lead $$lead ticks, Q-filter M $$qf): $$ir Ir / $$n ticks = $$((ir / n)) Ir per tick"; \
	  valgrind --tool=callgrind --toggle-collect=bench_end --callgrind-out-file=$$cg.end \
	    $(BENCH_ILC) endrep 3 >/dev/null 2>&1 && \
	  ir=$$(callgrind_annotate $$cg.end 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",","",$$1); print $$1}'); \
	  echo "ilc_end_repetition (F rectangle table): $$ir Ir / 3 calls = $$((ir / 3)) Ir per call"
	@echo; echo "== bench-ilc: Cortex-M4 (arm-none-eabi-gcc $(ILC_M4_FLAGS))"
	@if command -v arm-none-eabi-gcc >/dev/null; then \
	  mkdir -p $(BUILD)/m4-ilc; \
	  arm-none-eabi-gcc $(ILC_M4_FLAGS) -c firmware/core/ilc.c -o $(BUILD)/m4-ilc/ilc.o && \
	  arm-none-eabi-gcc $(ILC_M4_FLAGS) -c firmware/core/ilc_front.c -o $(BUILD)/m4-ilc/ilc_front.o && \
	  arm-none-eabi-gcc $(ILC_M4_FLAGS) -c firmware/core/ilc_persist.c -o $(BUILD)/m4-ilc/ilc_persist.o && \
	  arm-none-eabi-size $(BUILD)/m4-ilc/ilc.o $(BUILD)/m4-ilc/ilc_front.o $(BUILD)/m4-ilc/ilc_persist.o && \
	  printf '#include "ilc.h"\nilc_state_t ilc_bench_state;\n' > $(BUILD)/m4-ilc/sz.c && \
	  arm-none-eabi-gcc $(ILC_M4_FLAGS) -fno-common -c $(BUILD)/m4-ilc/sz.c -o $(BUILD)/m4-ilc/sz.o && \
	  hex=$$(arm-none-eabi-nm -S $(BUILD)/m4-ilc/sz.o | awk '/ilc_bench_state/ {print $$2}'); \
	  echo "sizeof(ilc_state_t) on Cortex-M4: $$((16#$$hex)) bytes (RAM, one instance)"; \
	else echo "arm-none-eabi-gcc not installed"; fi
BENCH_TARGETS += bench-ilc
