# tests/modes: closed-loop tests of the book's modes (firmware/core/mode_*.c, host build) against
# a double-precision planar 2R arm + linear elastic wall simulated in the test (armsim.c), and
# the tests of tools/gen_model.py.  `make test-modes` (part of `make test`).
MODES_LOOP_SRCS := $(sort $(wildcard tests/modes/test_loop_*.c))
MODES_LOOP_BINS := $(patsubst tests/modes/%.c,$(BUILD)/host/tests/modes/%,$(MODES_LOOP_SRCS))
MODES_LOOP_COMMON := $(BUILD)/host/tests/modes/armsim.o $(BUILD)/host/tests/ref/dyn_ref.o \
                     $(BUILD)/host/tests/ref/modes_ref.o

$(BUILD)/host/tests/modes/test_loop_%: $(BUILD)/host/tests/modes/test_loop_%.o \
                                       $(MODES_LOOP_COMMON) $(BUILD)/host/libcore.a
	$(CXX) -o $@ $^ -lcmocka -lm
.SECONDARY: $(patsubst %,%.o,$(MODES_LOOP_BINS)) $(MODES_LOOP_COMMON)
-include $(patsubst %,%.d,$(MODES_LOOP_BINS)) $(BUILD)/host/tests/modes/armsim.d

# the generated model against MuJoCo's own inertia of the plant model (links libplant)
MODEL_VS_PLANT := $(BUILD)/sim/tests/test_model_vs_plant
$(BUILD)/sim/obj/tests/modes/test_model_vs_plant.o: tests/modes/test_model_vs_plant.cc $(CORE_GEN_HDRS)
	@mkdir -p $(@D)
	$(CXX) $(CXX_STD) $(WARN) -O2 -g -MMD -MP -Isim -Ifirmware/core -I$(BUILD)/gen -c $< -o $@
$(MODEL_VS_PLANT): $(BUILD)/sim/obj/tests/modes/test_model_vs_plant.o $(BUILD)/sim/libplant.a \
                   $(BUILD)/host/libcore.a
	@mkdir -p $(@D)
	$(CXX) -o $@ $^ -lmujoco -lm
-include $(BUILD)/sim/obj/tests/modes/test_model_vs_plant.d

.PHONY: test-modes test-gen-model test-model-vs-plant
test-model-vs-plant: $(MODEL_VS_PLANT)
	$(MODEL_VS_PLANT)
test-modes: $(MODES_LOOP_BINS) test-gen-model test-model-vs-plant
	@mkdir -p $(BUILD)/junit; fail=0; for t in $(MODES_LOOP_BINS); do n=$$(basename $$t); \
	  echo "== $$n"; $$t || fail=1; rm -f $(BUILD)/junit/modes-$$n*.xml; \
	  CMOCKA_MESSAGE_OUTPUT=xml CMOCKA_XML_FILE=$(BUILD)/junit/modes-$$n-%g.xml $$t >/dev/null 2>&1; \
	done; exit $$fail

test-gen-model: | deps
	$(PY) tests/modes/test_gen_model.py

TEST_TARGETS += test-modes
ALL_TARGETS += $(MODES_LOOP_BINS) $(MODEL_VS_PLANT)

# Instructions per mode step (valgrind callgrind, --toggle-collect on the step function): one
# closed-loop run per scheme, Ir of the step function and everything it calls / steps.
BENCH_MODES := $(BUILD)/host/tests/modes/bench_modes
$(BENCH_MODES): $(BUILD)/host/tests/modes/bench_modes.o $(MODES_LOOP_COMMON) $(BUILD)/host/libcore.a
	$(CXX) -o $@ $^ -lm
.PHONY: bench-modes
bench-modes: $(BENCH_MODES)
	@echo "instructions per mode step (callgrind, host -O2 build, 4000 closed-loop ticks)"; \
	for m in S8:compliance S1:impedance S10:impedance S11:impedance S14:forcereg S15:forcereg \
	         S16:parallel S17:parallel S18:parallel S20:stiffadapt; do \
	  s=$${m%%:*}; f=mode_$${m#*:}_step; \
	  ir=$$(valgrind --tool=callgrind --toggle-collect=$$f --callgrind-out-file=/dev/null \
	        $(BENCH_MODES) $$s 4000 2>&1 | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'); \
	  if [ -z "$$ir" ]; then echo "bench-modes: $$s: no callgrind figure"; exit 1; fi; \
	  echo "  $$s ($$f): $$((ir / 4000)) instructions/step"; done
BENCH_TARGETS += bench-modes
ALL_TARGETS += $(BENCH_MODES)

# Model-level comparison of the modes on one task (docs/modes.md §9): `make report-modes`
COMPARE_MODES := $(BUILD)/host/tests/modes/compare_modes
$(COMPARE_MODES): $(BUILD)/host/tests/modes/compare_modes.o $(MODES_LOOP_COMMON) $(BUILD)/host/libcore.a
	$(CXX) -o $@ $^ -lm
.PHONY: report-modes
report-modes: $(COMPARE_MODES)
	@$(COMPARE_MODES) 0 && echo && $(COMPARE_MODES) 0.1
ALL_TARGETS += $(COMPARE_MODES)
