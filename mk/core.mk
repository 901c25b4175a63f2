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
