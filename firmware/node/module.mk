# firmware/node: the controller's bus protocol as a pure state machine (node.h, docs/node.md):
# portable C11 with the core's rules, run by every port (posix scara-fc, the STM32G474 image).
#   $(BUILD)/<cfg>/libnode.a for each core configuration (host o0 asan), linked by the posix
#   port and the unit tests; $(BUILD)/cortex-m/firmware/node/*.o for the Cortex-M images.
# The objects wait for the core library and the bus library's portable half of their
# configuration (order-only): they are made after every generated header the node includes
# (params_gen.h, ...; canmsg.h of hil/bus) exists.  The node includes the bus library's headers
# (can_e2e.h, canmsg.h: BUS_CPPFLAGS, hil/bus/module.mk, read later: used in the recipes only).
NODE_DIR := firmware/node
NODE_SRCS := $(sort $(wildcard $(NODE_DIR)/*.c))
define node_cfg
NODE_OBJS_$(1) := $$(patsubst %.c,$(BUILD)/$(1)/%.o,$(NODE_SRCS))
$(BUILD)/$(1)/$(NODE_DIR)/%.o: $(NODE_DIR)/%.c | $(BUILD)/$(1)/libcore.a $(BUILD)/$(1)/libbus.a
	@mkdir -p $$(@D)
	$$(CC) $$(CORE_STD) $$(WARN) $$(CFG_$(1)_CFLAGS) $$(CPPFLAGS_COMMON) $$(BUS_CPPFLAGS) -I$(NODE_DIR) -c $$< -o $$@
$(BUILD)/$(1)/libnode.a: $$(NODE_OBJS_$(1))
	rm -f $$@ && ar rcs $$@ $$^
-include $$(NODE_OBJS_$(1):.o=.d)
endef
$(foreach c,$(CORE_CFGS),$(eval $(call node_cfg,$(c))))
# the target's objects (mk/cross.mk's compiler and flags, expanded when the recipe runs)
NODE_CROSS_OBJS := $(patsubst %.c,$(BUILD)/cortex-m/%.o,$(NODE_SRCS))
$(BUILD)/cortex-m/$(NODE_DIR)/%.o: $(NODE_DIR)/%.c | $(BUILD)/cortex-m/libcore.a $(BUILD)/cortex-m/libbus.a
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(CROSS_INC) $(BUS_CPPFLAGS) -I$(NODE_DIR) -c $< -o $@
-include $(NODE_CROSS_OBJS:.o=.d)
ALL_TARGETS += $(BUILD)/host/libnode.a
LINT_SRCS += $(NODE_SRCS)
# linted with the core's rules; the bus library's headers (hil/bus) are on the include path
$(patsubst %,$(BUILD)/lint/%.tidy,$(NODE_SRCS)): LINT_CPPFLAGS += -Ihil/bus -I$(BUILD)/gen/bus
$(patsubst %,$(BUILD)/lint/%.cppcheck,$(NODE_SRCS)): CPPCHECK_FLAGS += -Ihil/bus -I$(BUILD)/gen/bus
