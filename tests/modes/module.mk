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

.PHONY: test-modes test-gen-model
test-modes: $(MODES_LOOP_BINS) test-gen-model
	@mkdir -p $(BUILD)/junit; fail=0; for t in $(MODES_LOOP_BINS); do n=$$(basename $$t); \
	  echo "== $$n"; $$t || fail=1; rm -f $(BUILD)/junit/modes-$$n*.xml; \
	  CMOCKA_MESSAGE_OUTPUT=xml CMOCKA_XML_FILE=$(BUILD)/junit/modes-$$n-%g.xml $$t >/dev/null 2>&1; \
	done; exit $$fail

test-gen-model: | deps
	$(PY) tests/modes/test_gen_model.py

TEST_TARGETS += test-modes
ALL_TARGETS += $(MODES_LOOP_BINS)
