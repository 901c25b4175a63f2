# SocketCAN vcan for HIL sessions and tests (docs/vcan.md).
#   make vm          the guest's kernel (vmlinux) and initramfs under $(BUILD)/vm
#   make test-vcan   vcan tests through tools/vcan/run-on-vcan (native or in the guest)
#   make bench-vcan  boot time, per-run overhead and CAN_RAW round trip (figures, not a test)
# Each depends on deps-vcan (mk/deps.mk: QEMU and the kernel image, installed only for these).
# tools/vcan/run-on-vcan builds $(BUILD)/vm itself when needed (it reads BUILD from the
# environment), so it also works outside make.
VCAN_TOOL := $(BUILD)/tests/vcan/can_raw_tool
VCAN_RUN := tools/vcan/run-on-vcan

.PHONY: vm test-vcan bench-vcan
vm: deps-vcan
	tools/vm/build-vm $(BUILD)/vm

$(VCAN_TOOL): tests/vcan/can_raw_tool.c
	@mkdir -p $(@D)
	$(CC) -std=c11 $(WARN) -O2 -o $@ $<

test-vcan: $(VCAN_TOOL) | deps-vcan
	BUILD=$(BUILD) PY=$(PY) tests/vcan/test-vcan.sh $(BUILD) $(VCAN_TOOL)

bench-vcan: $(VCAN_TOOL) | deps-vcan
	BUILD=$(BUILD) tools/vm/bench-vcan.sh $(BUILD) $(VCAN_TOOL)

ALL_TARGETS += $(VCAN_TOOL)
TEST_TARGETS += test-vcan
BENCH_TARGETS += bench-vcan

# make hil-vcan: a HIL session (HIL_SCENARIO, default hil/scenarios/default.toml; HIL_OUT) with
# both processes on SocketCAN vcan0, natively or in the guest (run-on-vcan prints which).  The
# binaries are built here on the host first; the runner in the guest does not build.  The guest
# is slow (TCG): the default session takes minutes, hence a one-hour default timeout
# (VM_TIMEOUT overrides it).
.PHONY: hil-vcan
hil-vcan: deps deps-vcan $(BUILD)/bin/scara-fc $(BUILD)/bin/scara-plant
	@BUILD=$(BUILD) HIL_PYTHON=$(CURDIR)/$(PY) VM_TIMEOUT=$${VM_TIMEOUT:-3600} tools/vcan/run-on-vcan \
	  hil/run $(HIL_SCENARIO) --transport socketcan:vcan0 --build $(BUILD) --no-build \
	  $(if $(HIL_OUT),--out $(HIL_OUT) --force)

# issue 7's session test on vcan0 (tests/vcan/test-hil-vcan.sh): a short lockstep session on
# socketcan:vcan0 and the same over the LCM tunnel in one guest run, compared bit for bit; both
# directions seen by a parallel candump; every logged frame decoded by cantools; canplayer replay.
.PHONY: test-hil-vcan
test-hil-vcan: deps deps-vcan $(BUILD)/bin/scara-fc $(BUILD)/bin/scara-plant
	BUILD=$(BUILD) PY=$(PY) tests/vcan/test-hil-vcan.sh $(BUILD)
# in `make test` (issue 7): about 3 minutes under TCG on this machine; the slowest test target.
TEST_TARGETS += test-hil-vcan
