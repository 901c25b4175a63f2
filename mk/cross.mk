# `make cross`: the Cortex-M4F image (arm-none-eabi-gcc, hard-float ABI) of an STM32F4-class
# part, with ALL of the core (libcore.a for the target, linked whole), checked by
# tools/cross/check_image.py: prints flash/RAM use; fails on heap, soft-float/double helpers,
# float instructions in the core, or dynamic stack frames in the core.
#
# Also built here (used by tests/cross/module.mk): the emulator image for
# `qemu-system-arm -M mps2-an386` (semihosting, PORT_QEMU_TICKS ticks, then a report).
#
# Variables for the check tests (tests/cross): CROSS_IMG = folder of the image (default
# $(CROSS)); CROSS_SCRATCH = one extra C file compiled with the core's flags and treated as core;
# CROSS_STACK_ROOTS = the roots of the worst-case stack analysis.
ARM_PREFIX ?= arm-none-eabi-
ARM_CC := $(ARM_PREFIX)gcc
ARM_AR := $(ARM_PREFIX)ar
ARM_ARCH := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
CROSS := $(BUILD)/cortex-m
CROSS_IMG ?= $(CROSS)
CROSS_SCRATCH ?=
# functions whose worst-case stack is summed (interrupts on top of main); tests add more
CROSS_STACK_ROOTS ?= main SysTick_Handler
CROSS_CFLAGS := $(ARM_ARCH) $(CORE_STD) $(WARN) -O2 -g -ffunction-sections -fdata-sections \
  -fstack-usage -fcallgraph-info=su -MMD -MP
PORT_DIR := firmware/port/cortex-m
CROSS_INC := -Ifirmware/core -I$(BUILD)/gen -I$(PORT_DIR)

# the core for the target
CROSS_CORE_OBJS := $(patsubst %.c,$(CROSS)/%.o,$(CORE_SRCS)) \
                   $(patsubst $(BUILD)/gen/%.c,$(CROSS)/gen/%.o,$(CORE_GEN_SRCS))
$(CROSS)/firmware/core/%.o: firmware/core/%.c $(CORE_GEN_HDRS) | deps
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(CROSS_INC) -c $< -o $@
$(CROSS)/gen/%.o: $(BUILD)/gen/%.c $(CORE_GEN_HDRS) | deps
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(CROSS_INC) -c $< -o $@
$(CROSS)/libcore.a: $(CROSS_CORE_OBJS)
	rm -f $@ && $(ARM_AR) rcs $@ $^

# the port: product objects and emulator objects (25 MHz clock, a fixed number of ticks)
PORT_SRCS := startup.c main.c tick.c
PORT_OBJS := $(patsubst %.c,$(CROSS)/port/%.o,$(PORT_SRCS))
QEMU_TICKS ?= 100
QEMU_DEFS := -DPORT_CPU_HZ=25000000U -DPORT_QEMU_TICKS=$(QEMU_TICKS)
QEMU_OBJS := $(patsubst %.c,$(CROSS)/port-qemu/%.o,$(PORT_SRCS) semihost.c) \
             $(CROSS)/port-qemu/tests/qemu_report.o $(CROSS)/port-qemu/tests/fix_digest.o
$(CROSS)/port/%.o: $(PORT_DIR)/%.c $(CORE_GEN_HDRS) | deps
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(CROSS_INC) -c $< -o $@
$(CROSS)/port-qemu/%.o: $(PORT_DIR)/%.c $(CORE_GEN_HDRS) | deps
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(QEMU_DEFS) $(CROSS_INC) -c $< -o $@
$(CROSS)/port-qemu/tests/%.o: tests/cross/%.c | deps
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(QEMU_DEFS) $(CROSS_INC) -Itests/cross -c $< -o $@

# the scratch file of a check test, compiled like the core
CROSS_SCRATCH_OBJ := $(if $(CROSS_SCRATCH),$(CROSS_IMG)/scratch/$(basename $(notdir $(CROSS_SCRATCH))).o)
ifneq ($(CROSS_SCRATCH),)
$(CROSS_SCRATCH_OBJ): $(CROSS_SCRATCH) | deps
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_CFLAGS) $(CROSS_INC) -c $< -o $@
endif

# newlib-nano and nosys stubs are linked so that an accidental malloc links and is then named
# by check_image.py, instead of failing with an obscure undefined _sbrk.
CROSS_LDFLAGS := $(ARM_ARCH) -nostartfiles --specs=nano.specs --specs=nosys.specs -L$(PORT_DIR) \
  -Wl,--cref -Wl,--no-warn-rwx-segments
CROSS_IMAGE := $(CROSS_IMG)/scara-fc.elf
QEMU_IMAGE := $(CROSS)/scara-fc-qemu.elf
$(CROSS_IMAGE): $(PORT_OBJS) $(CROSS_SCRATCH_OBJ) $(CROSS)/libcore.a $(PORT_DIR)/stm32f4.ld \
                $(PORT_DIR)/sections.ld
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_LDFLAGS) -T stm32f4.ld -Wl,-Map=$@.map -o $@ $(PORT_OBJS) $(CROSS_SCRATCH_OBJ) \
	  -Wl,--whole-archive $(CROSS)/libcore.a -Wl,--no-whole-archive
$(QEMU_IMAGE): $(QEMU_OBJS) $(CROSS)/libcore.a $(PORT_DIR)/mps2-an386.ld $(PORT_DIR)/sections.ld
	@mkdir -p $(@D)
	$(ARM_CC) $(CROSS_LDFLAGS) -T mps2-an386.ld -Wl,-Map=$@.map -o $@ $(QEMU_OBJS) \
	  -Wl,--whole-archive $(CROSS)/libcore.a -Wl,--no-whole-archive

CHECK_IMAGE = $(PY) tools/cross/check_image.py --elf $(CROSS_IMAGE) --map $(CROSS_IMAGE).map \
  --flash 0x08000000:0x100000 --ram 0x20000000:0x20000 --ccm 0x10000000:0x10000 \
  --core-objs $(CROSS_CORE_OBJS) $(CROSS_SCRATCH_OBJ) \
  --callgraph $(patsubst %.o,%.ci,$(PORT_OBJS) $(CROSS_CORE_OBJS) $(CROSS_SCRATCH_OBJ)) \
  --stack-root $(CROSS_STACK_ROOTS) --stack-reserve 8192

.PHONY: cross cross-image
# deps first (the toolchain and the venv), then the image in a sub-make, then the checks
cross: deps
	@$(MAKE) --no-print-directory cross-image cross-g4-image

cross-image: $(CROSS_IMAGE)
	@echo "cross: $(CROSS_IMAGE) (Cortex-M4F, STM32F4-class: 1 MiB flash, 128 KiB RAM + 64 KiB CCM)"
	@$(CHECK_IMAGE)

-include $(CROSS_CORE_OBJS:.o=.d) $(PORT_OBJS:.o=.d) $(QEMU_OBJS:.o=.d)

# the port is linted with the core's rules too, parsed for the target (inline asm, registers)
PORT_LINT_SRCS := $(addprefix $(PORT_DIR)/,$(PORT_SRCS) semihost.c)
LINT_SRCS += $(PORT_LINT_SRCS)
$(patsubst %,$(BUILD)/lint/%.tidy,$(PORT_LINT_SRCS)): LINT_CPPFLAGS += -I$(PORT_DIR) \
  --target=arm-none-eabi -mcpu=cortex-m4 -mthumb -DPORT_QEMU_TICKS=10
$(patsubst %,$(BUILD)/lint/%.cppcheck,$(PORT_LINT_SRCS)): CPPCHECK_FLAGS += -I$(PORT_DIR)

# the STM32G474 reference target (issue 17): cross-g4, flash
include firmware/port/stm32g4/g4.mk
