# The firmware core as a static library, once per configuration (host -O2, o0, asan).
# Fragments may add generated core sources with CORE_GEN_SRCS (paths under $(BUILD)/gen/) and
# generated headers the core includes with CORE_GEN_HDRS.
CORE_SRCS := $(sort $(wildcard firmware/core/*.c))
define core_cfg
CORE_OBJS_$(1) := $$(patsubst %.c,$(BUILD)/$(1)/%.o,$$(CORE_SRCS)) \
                  $$(patsubst $(BUILD)/gen/%.c,$(BUILD)/$(1)/gen/%.o,$$(CORE_GEN_SRCS))
$(BUILD)/$(1)/firmware/core/%.o: firmware/core/%.c $$(CORE_GEN_HDRS)
	@mkdir -p $$(@D)
	$$(CC) $$(CORE_STD) $$(WARN) $$(CFG_$(1)_CFLAGS) $$(CPPFLAGS_COMMON) -c $$< -o $$@
$(BUILD)/$(1)/gen/%.o: $(BUILD)/gen/%.c $$(CORE_GEN_HDRS)
	@mkdir -p $$(@D)
	$$(CC) $$(CORE_STD) $$(WARN) $$(CFG_$(1)_CFLAGS) $$(CPPFLAGS_COMMON) -c $$< -o $$@
$(BUILD)/$(1)/libcore.a: $$(CORE_OBJS_$(1))
	@mkdir -p $$(@D)
	rm -f $$@ && ar rcs $$@ $$^
-include $$(CORE_OBJS_$(1):.o=.d)
endef
$(foreach c,$(CORE_CFGS),$(eval $(call core_cfg,$(c))))
ALL_TARGETS += $(BUILD)/host/libcore.a
LINT_SRCS += $(CORE_SRCS)

# `make test-core-size`: the core's size rules of issue 16 (tools/check_core_size.py: no file in
# firmware/core over 500 lines, no function over 120), run by the tool's own tests, which also
# make it fail on files built to break each rule (tests/tools/test_check_core_size.py).
.PHONY: test-core-size
test-core-size: | deps ## the core's size rules: no file in firmware/core over 500 lines, no function over 120 (tools/check_core_size.py)
	@mkdir -p $(BUILD)/junit
	$(PY) -m pytest -q -p no:cacheprovider tests/tools/test_check_core_size.py \
	  --junitxml=$(BUILD)/junit/core-size.xml -o junit_suite_name=core-size
TEST_TARGETS += test-core-size

# `make test-layers`: what may include what (tools/check_layers.py, docs/architecture.md
# "Layers"), and the checker itself on trees built to break each rule.
.PHONY: test-layers
test-layers: | deps ## the folders' layers: every #include resolves to a folder the includer may use (tools/check_layers.py)
	@mkdir -p $(BUILD)/junit
	$(PY) -m pytest -q -p no:cacheprovider tests/tools/test_check_layers.py \
	  --junitxml=$(BUILD)/junit/layers.xml -o junit_suite_name=layers
TEST_TARGETS += test-layers
