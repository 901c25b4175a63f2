# SocketCAN vcan for HIL sessions and tests (docs/vcan.md).
#   make vm          the guest's kernel (vmlinux) and initramfs under $(BUILD)/vm
#   make test-vcan   vcan tests through tools/vcan/run-on-vcan (native or in the guest)
#   make bench-vcan  boot time, per-run overhead and CAN_RAW round trip (figures, not a test)
# tools/vcan/run-on-vcan builds $(BUILD)/vm itself when needed (it reads BUILD from the
# environment), so it also works outside make.
VCAN_TOOL := $(BUILD)/tests/vcan/can_raw_tool
VCAN_RUN := tools/vcan/run-on-vcan
export BUILD

.PHONY: vm test-vcan bench-vcan
vm:
	tools/vm/build-vm $(BUILD)/vm

$(VCAN_TOOL): tests/vcan/can_raw_tool.c
	@mkdir -p $(@D)
	$(CC) -std=c11 $(WARN) -O2 -o $@ $<

test-vcan: $(VCAN_TOOL)
	PY=$(PY) tests/vcan/test-vcan.sh $(BUILD) $(VCAN_TOOL)

bench-vcan: $(VCAN_TOOL)
	tools/vm/bench-vcan.sh $(BUILD) $(VCAN_TOOL)

ALL_TARGETS += $(VCAN_TOOL)
TEST_TARGETS += test-vcan
BENCH_TARGETS += bench-vcan
