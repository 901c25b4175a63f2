# `make deps`: Debian packages (tools/deps/debian-packages.txt) and the Python venv
# (tools/requirements.txt).  Idempotent; tools/deps/install.sh names every package it checks and
# says what it installs.  Packages only some targets need come in their own steps, which those
# targets depend on: deps-vcan (the vcan VM: QEMU, a kernel image; tools/deps/debian-vcan.txt)
# and deps-report (headless Chromium for test-report; tools/deps/debian-report.txt), deps-fuzz
# (clang-14 and its libFuzzer runtime for tests/fuzz; tools/deps/debian-fuzz.txt).  `make test`
# runs those targets, so it installs them too; `make`, `make hil` do not.
VENV := .venv
PY := $(VENV)/bin/python
DEPS_STAMP := $(VENV)/.deps-stamp
.PHONY: deps deps-vcan deps-report deps-fuzz
deps: $(DEPS_STAMP) ## the build's and the tools' Debian packages and the Python venv .venv (says what it installs)
$(DEPS_STAMP): tools/deps/debian-packages.txt tools/requirements.txt tools/deps/install.sh
	bash tools/deps/install.sh tools/deps/debian-packages.txt
	touch $@
deps-vcan: $(VENV)/.deps-vcan-stamp ## the vcan VM's Debian packages (QEMU x86, kernel image, busybox), for the vcan targets only
$(VENV)/.deps-vcan-stamp: tools/deps/debian-vcan.txt tools/deps/install.sh | $(DEPS_STAMP)
	bash tools/deps/install.sh --no-venv tools/deps/debian-vcan.txt
	touch $@
deps-report: $(VENV)/.deps-report-stamp ## headless Chromium, for test-report's browser check of report.html
$(VENV)/.deps-report-stamp: tools/deps/debian-report.txt tools/deps/install.sh | $(DEPS_STAMP)
	bash tools/deps/install.sh --no-venv tools/deps/debian-report.txt
	touch $@
deps-fuzz: $(VENV)/.deps-fuzz-stamp
$(VENV)/.deps-fuzz-stamp: tools/deps/debian-fuzz.txt tools/deps/install.sh | $(DEPS_STAMP)
	bash tools/deps/install.sh --no-venv tools/deps/debian-fuzz.txt
	touch $@
