# tests/cross: `make cross` is checked as part of `make test` (tests/cross/test_cross.py):
# the image passes, each check fires on a scratch file, and the emulator image (qemu
# mps2-an386) gives the same bits as the host.
CROSS_HOST_DIGEST := $(BUILD)/host/tests/cross/fix_digest_host
CROSS_HOST_OBJS := $(BUILD)/host/tests/cross/fix_digest_host.o $(BUILD)/host/tests/cross/fix_digest.o \
                   $(BUILD)/host/port-cortex-m/tick.o
# order-only on the host core library: the generated core headers exist before these compile
$(BUILD)/host/tests/cross/%.o: tests/cross/%.c | $(BUILD)/host/libcore.a
	@mkdir -p $(@D)
	$(CC) $(CORE_STD) $(WARN) $(CFG_host_CFLAGS) $(CPPFLAGS_COMMON) -Ifirmware/port/cortex-m -Itests/cross -c $< -o $@
$(BUILD)/host/port-cortex-m/tick.o: firmware/port/cortex-m/tick.c | $(BUILD)/host/libcore.a
	@mkdir -p $(@D)
	$(CC) $(CORE_STD) $(WARN) $(CFG_host_CFLAGS) $(CPPFLAGS_COMMON) -Ifirmware/port/cortex-m -c $< -o $@
$(CROSS_HOST_DIGEST): $(CROSS_HOST_OBJS) $(BUILD)/host/libcore.a
	$(CC) -o $@ $(CROSS_HOST_OBJS) $(BUILD)/host/libcore.a
-include $(CROSS_HOST_OBJS:.o=.d)

.PHONY: test-cross
test-cross: $(CROSS_HOST_DIGEST) | deps
	@MAKE="$(MAKE)" $(PY) tests/cross/test_cross.py --build $(BUILD) --junit $(BUILD)/junit/cross.xml \
	  --host-digest $(CROSS_HOST_DIGEST) --qemu-ticks $(QEMU_TICKS)
TEST_TARGETS += test-cross
ALL_TARGETS += $(CROSS_HOST_DIGEST)
