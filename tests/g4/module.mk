# tests/g4: the STM32G474 drivers (firmware/port/stm32g4) on the host against a register model
# (tests/g4/g4_model*.c; the drivers built with -DG4_REG_MODEL). One CMocka binary per driver;
# `make test-g4` runs them (console, then JUnit XML under $(BUILD)/junit), plain and under
# ASan+UBSan. Part of `make test`.
G4T_DRV := g4_clock g4_fdcan g4_tim g4_iwdg g4_flash g4_ilcstore g4_node g4_fault
G4T_MODEL := g4_model g4_model_fdcan
G4T_NAMES := test_g4_fdcan test_g4_tim test_g4_iwdg test_g4_flash test_g4_clock test_g4_node
G4T_DEFS := -DG4_REG_MODEL -DG4_WAIT_READS=2000U
G4T_INC := -Ifirmware/node -Ifirmware/port/stm32g4 -Itests/g4 $(BUS_CPPFLAGS)

define g4t_cfg
$(BUILD)/$(1)/g4/drv/%.o: firmware/port/stm32g4/%.c $$(CORE_GEN_HDRS) $(BUS_GEN_CODEC) | $(BUILD)/$(1)/libcore.a
	@mkdir -p $$(@D)
	$$(CC) $$(CORE_STD) $$(WARN) $$(CFG_$(1)_CFLAGS) $$(CPPFLAGS_COMMON) $(G4T_DEFS) $(G4T_INC) -c $$< -o $$@
$(BUILD)/$(1)/g4/t/%.o: tests/g4/%.c $$(CORE_GEN_HDRS) $(BUS_GEN_CODEC) | $(BUILD)/$(1)/libcore.a
	@mkdir -p $$(@D)
	$$(CC) -std=c11 $$(WARN) -Wno-conversion $$(CFG_$(1)_CFLAGS) $$(CPPFLAGS_COMMON) $(G4T_DEFS) $(G4T_INC) -c $$< -o $$@
G4T_OBJS_$(1) := $$(patsubst %,$(BUILD)/$(1)/g4/drv/%.o,$(G4T_DRV)) $$(patsubst %,$(BUILD)/$(1)/g4/t/%.o,$(G4T_MODEL))
$(BUILD)/$(1)/g4/test_g4_%: $(BUILD)/$(1)/g4/t/test_g4_%.o $$(G4T_OBJS_$(1)) $(BUILD)/$(1)/libnode.a $(BUILD)/$(1)/libcore.a $(BUILD)/$(1)/libbus.a
	$$(CC) $$(CFG_$(1)_LDFLAGS) -o $$@ $$< $$(G4T_OBJS_$(1)) $(BUILD)/$(1)/libnode.a $(BUILD)/$(1)/libcore.a $(BUILD)/$(1)/libbus.a -lcmocka
G4T_BINS_$(1) := $$(patsubst %,$(BUILD)/$(1)/g4/%,$(G4T_NAMES))
.SECONDARY: $$(patsubst %,$(BUILD)/$(1)/g4/t/%.o,$(G4T_NAMES)) $$(G4T_OBJS_$(1))
-include $$(wildcard $(BUILD)/$(1)/g4/*/*.d)
endef
$(foreach c,host asan,$(eval $(call g4t_cfg,$(c))))

.PHONY: test-g4
test-g4: $(G4T_BINS_host) $(G4T_BINS_asan) ## the STM32G474 drivers against the register model (tests/g4), and make flash's checks
	@mkdir -p $(BUILD)/junit; fail=0; for t in $(G4T_BINS_host); do n=$$(basename $$t); \
	  echo "== $$n"; $$t || fail=1; rm -f $(BUILD)/junit/g4-$$n*.xml; \
	  CMOCKA_MESSAGE_OUTPUT=xml CMOCKA_XML_FILE=$(BUILD)/junit/g4-$$n-%g.xml $$t >/dev/null 2>&1; \
	done; for t in $(G4T_BINS_asan); do echo "== asan $$(basename $$t)"; $$t >/dev/null 2>&1 || \
	  { $$t; fail=1; }; done; $(PY) tests/g4/test_flash_g4.py || fail=1; exit $$fail
TEST_TARGETS += test-g4
ALL_TARGETS += $(G4T_BINS_host)
