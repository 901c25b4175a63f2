# The STM32G474 image (included by mk/cross.mk; `make cross` builds it after the STM32F4-class
# image): firmware/port/stm32g4/ (startup, clock, FDCAN1, TIM2 tick, IWDG, flash + ILC store,
# fault path, the bus node around firmware/node) linked with the whole core, the portable
# node and the bus library's portable half (hil/bus: E2E and the generated codec,
# $(BUILD)/cortex-m/libbus.a). Outputs in $(BUILD)/stm32g4/:
# scara-fc-g4.elf, .bin (raw, from 0x08000000), .hex (Intel HEX), .map; the size report and
# tools/cross/check_image.py's checks (no heap, no float in the core, bounded stacks).
# `make flash` programs the .elf with Debian's openocd through an ST-Link
# (docs/target-stm32g474.md); `make flash FLASH_DRY=1` prints the command and checks the
# configuration files without touching hardware.
G4_DIR := firmware/port/stm32g4
G4 := $(BUILD)/stm32g4
G4_SRCS := g4_startup.c g4_main.c g4_clock.c g4_fdcan.c g4_tim.c g4_iwdg.c g4_flash.c \
           g4_ilcstore.c g4_node.c g4_fault.c
G4_OBJS := $(patsubst %.c,$(G4)/%.o,$(G4_SRCS)) $(NODE_CROSS_OBJS)
G4_INC := -Ifirmware/core -Ifirmware/node -I$(BUILD)/gen $(BUS_CPPFLAGS) -I$(G4_DIR) -I$(PORT_DIR)
G4_ELF := $(G4)/scara-fc-g4.elf
ARM_OBJCOPY := $(ARM_PREFIX)objcopy
ARM_SIZE := $(ARM_PREFIX)size

$(G4)/%.o: $(G4_DIR)/%.c $(CORE_GEN_HDRS) $(BUS_GEN_CODEC) | deps
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(G4_INC) -c $< -o $@
$(G4_ELF): $(G4_OBJS) $(CROSS)/libcore.a $(CROSS)/libbus.a $(G4_DIR)/stm32g474.ld
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_LDFLAGS) -L$(G4_DIR) -T stm32g474.ld -Wl,-Map=$@.map -o $@ $(G4_OBJS) \
	  -Wl,--whole-archive $(CROSS)/libcore.a $(CROSS)/libbus.a -Wl,--no-whole-archive
-include $(G4_OBJS:.o=.d)
$(G4)/scara-fc-g4.bin: $(G4_ELF)
	$(ARM_OBJCOPY) -O binary $< $@
$(G4)/scara-fc-g4.hex: $(G4_ELF)
	$(ARM_OBJCOPY) -O ihex $< $@

G4_CHECK = $(PY) tools/cross/check_image.py --elf $(G4_ELF) --map $(G4_ELF).map \
  --flash 0x08000000:0x40000 --ram 0x20000000:0x20000 \
  --core-objs $(CROSS_CORE_OBJS) $(BUS_CROSS_OBJS) $(NODE_CROSS_OBJS) \
  --callgraph $(patsubst %.o,%.ci,$(G4_OBJS) $(CROSS_CORE_OBJS) $(BUS_CROSS_OBJS)) \
  --stack-root main TIM2_IRQHandler g4_fault_entry --stack-reserve 8192

.PHONY: cross-g4 cross-g4-image flash
cross-g4: deps ## the STM32G474 image only (.elf .bin .hex, size, checks; make cross builds it too)
	@$(MAKE) --no-print-directory cross-g4-image
cross-g4-image: $(G4_ELF) $(G4)/scara-fc-g4.bin $(G4)/scara-fc-g4.hex ## cross-g4 without make deps first
	@echo "cross-g4: $(G4_ELF) (STM32G474RE: 256 KiB flash bank 1 for the image, 128 KiB SRAM)"
	@$(G4_CHECK)
	@ls -l $(G4)/scara-fc-g4.bin $(G4)/scara-fc-g4.hex | awk '{print "  " $$NF ": " $$5 " B"}'

# openocd (Debian package openocd 0.12): ST-Link, STM32G4 target; program + verify + reset.
OPENOCD ?= openocd
OPENOCD_SCRIPTS ?= /usr/share/openocd/scripts
FLASH_DRY ?=
flash: cross-g4 ## program the G474 over an ST-Link with openocd (FLASH_DRY=1: print and check only)
	@$(PY) tools/cross/flash_g4.py --elf $(G4_ELF) --openocd $(OPENOCD) \
	  --scripts $(OPENOCD_SCRIPTS) $(if $(FLASH_DRY),--dry-run)

# linted with the core's rules, parsed for the target (inline asm, register addresses)
G4_LINT_SRCS := $(addprefix $(G4_DIR)/,$(G4_SRCS))
LINT_SRCS += $(G4_LINT_SRCS)
$(patsubst %,$(BUILD)/lint/%.tidy,$(G4_LINT_SRCS)): LINT_CPPFLAGS += -I$(G4_DIR) -Ifirmware/port/cortex-m -Ifirmware/node \
  --target=arm-none-eabi -mcpu=cortex-m4 -mthumb -isystem /usr/lib/arm-none-eabi/include $(BUS_CPPFLAGS)
$(patsubst %,$(BUILD)/lint/%.cppcheck,$(G4_LINT_SRCS)): CPPCHECK_FLAGS += -I$(G4_DIR) -Ifirmware/port/cortex-m -Ifirmware/node $(BUS_CPPFLAGS)
