# CMocka unit tests: every tests/unit/test_<module>.c becomes $(BUILD)/<cfg>/tests/test_<module>,
# linked with the core and node libraries of that configuration, the test support code (tests/support/*.c)
# and the double-precision references (tests/ref/*.cc, C++/Eigen).  Tests run in the host
# configuration (console output, then JUnit XML under $(BUILD)/junit) and under ASan+UBSan.
# A test may add objects with TEST_<module>_EXTRA (paths relative to $(BUILD)/<cfg>/).
# Every test also links the portable half of the bus library of its configuration
# ($(BUILD)/<cfg>/libbus.a: E2E and the generated codec, hil/bus/module.mk).
UNIT_SRCS := $(sort $(wildcard tests/unit/test_*.c))
UNIT_NAMES := $(patsubst tests/unit/%.c,%,$(UNIT_SRCS))
SUPPORT_SRCS := $(sort $(wildcard tests/support/*.c))
REF_SRCS := $(sort $(wildcard tests/ref/*.cc))
UNIT_CFGS := host asan o0
TEST_CPPFLAGS := $(CPPFLAGS_COMMON) $(BUS_CPPFLAGS) -Ifirmware/node -Itests/support -Itests/ref -I/usr/include/eigen3

define unit_cfg
SUPPORT_OBJS_$(1) := $$(patsubst %.c,$(BUILD)/$(1)/%.o,$$(SUPPORT_SRCS))
REF_OBJS_$(1) := $$(patsubst %.cc,$(BUILD)/$(1)/%.o,$$(REF_SRCS))
$(BUILD)/$(1)/tests/%.o: tests/%.c $$(CORE_GEN_HDRS) $(BUS_GEN_CODEC)
	@mkdir -p $$(@D)
	$$(CC) -std=c11 $$(WARN) -Wno-conversion $$(CFG_$(1)_CFLAGS) $$(TEST_CPPFLAGS) -c $$< -o $$@
$(BUILD)/$(1)/tests/%.o: tests/%.cc $$(CORE_GEN_HDRS)
	@mkdir -p $$(@D)
	$$(CXX) $$(CXX_STD) $$(WARN) -Wno-conversion $$(CFG_$(1)_CFLAGS) $$(TEST_CPPFLAGS) -c $$< -o $$@
$(BUILD)/$(1)/tests/test_%: $(BUILD)/$(1)/tests/unit/test_%.o $(BUILD)/$(1)/libnode.a $(BUILD)/$(1)/libcore.a $(BUILD)/$(1)/libbus.a $$(SUPPORT_OBJS_$(1)) $$(REF_OBJS_$(1))
	$$(CXX) $$(CFG_$(1)_LDFLAGS) -o $$@ $$< $$(addprefix $(BUILD)/$(1)/,$$(TEST_$$*_EXTRA)) $$(SUPPORT_OBJS_$(1)) $$(REF_OBJS_$(1)) $(BUILD)/$(1)/libnode.a $(BUILD)/$(1)/libbus.a $(BUILD)/$(1)/libcore.a -lcmocka -lm
-include $$(SUPPORT_OBJS_$(1):.o=.d) $$(REF_OBJS_$(1):.o=.d) $$(patsubst %,$(BUILD)/$(1)/tests/unit/%.d,$$(UNIT_NAMES))
UNIT_BINS_$(1) := $$(patsubst %,$(BUILD)/$(1)/tests/%,$$(UNIT_NAMES))
# keep the objects (they are intermediate files of the pattern chain)
.SECONDARY: $$(patsubst %,$(BUILD)/$(1)/tests/unit/%.o,$$(UNIT_NAMES))
endef
$(foreach c,$(UNIT_CFGS),$(eval $(call unit_cfg,$(c))))

.PHONY: test-unit test-unit-asan test-unit-o0
# host: console run (the usual CMocka lines), then a JUnit XML run under $(BUILD)/junit
test-unit: $(UNIT_BINS_host)
	@mkdir -p $(BUILD)/junit; fail=0; for t in $^; do n=$$(basename $$t); \
	  echo "== $$n"; $$t || fail=1; rm -f $(BUILD)/junit/unit-$$n*.xml; \
	  CMOCKA_MESSAGE_OUTPUT=xml CMOCKA_XML_FILE=$(BUILD)/junit/unit-$$n-%g.xml $$t >/dev/null 2>&1; \
	done; exit $$fail
test-unit-asan: $(UNIT_BINS_asan)
	@fail=0; for t in $^; do echo "== asan $$(basename $$t)"; $$t || fail=1; done; exit $$fail
test-unit-o0: $(UNIT_BINS_o0)
	@fail=0; for t in $^; do echo "== o0 $$(basename $$t)"; $$t || fail=1; done; exit $$fail
TEST_TARGETS += test-unit test-unit-asan
ALL_TARGETS += $(UNIT_BINS_host)
