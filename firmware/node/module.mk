# firmware/node: the controller's bus protocol as a pure state machine (node.h, docs/node.md):
# portable C11 with the core's rules, run by every port (posix scara-fc, the STM32G474 image).
#   $(BUILD)/<cfg>/libnode.a for each core configuration (host o0 asan), linked by the posix
#   port and the unit tests; $(BUILD)/cortex-m/firmware/node/*.o for the Cortex-M images.
# The objects wait for the core library of their configuration (order-only): it is made after
# every generated header the node includes (canmsg.h, params_gen.h, ...) exists.
NODE_DIR := firmware/node
NODE_SRCS := $(sort $(wildcard $(NODE_DIR)/*.c))
define node_cfg
NODE_OBJS_$(1) := $$(patsubst %.c,$(BUILD)/$(1)/%.o,$(NODE_SRCS))
$(BUILD)/$(1)/$(NODE_DIR)/%.o: $(NODE_DIR)/%.c | $(BUILD)/$(1)/libcore.a
	@mkdir -p $$(@D)
	$$(CC) $$(CORE_STD) $$(WARN) $$(CFG_$(1)_CFLAGS) $$(CPPFLAGS_COMMON) -I$(NODE_DIR) -c $$< -o $$@
$(BUILD)/$(1)/libnode.a: $$(NODE_OBJS_$(1))
	rm -f $$@ && ar rcs $$@ $$^
-include $$(NODE_OBJS_$(1):.o=.d)
endef
$(foreach c,$(CORE_CFGS),$(eval $(call node_cfg,$(c))))
# the target's objects (mk/cross.mk's compiler and flags, expanded when the recipe runs)
NODE_CROSS_OBJS := $(patsubst %.c,$(BUILD)/cortex-m/%.o,$(NODE_SRCS))
$(BUILD)/cortex-m/$(NODE_DIR)/%.o: $(NODE_DIR)/%.c | $(BUILD)/cortex-m/libcore.a
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(CROSS_INC) -I$(NODE_DIR) -c $< -o $@
-include $(NODE_CROSS_OBJS:.o=.d)
ALL_TARGETS += $(BUILD)/host/libnode.a
LINT_SRCS += $(NODE_SRCS)
