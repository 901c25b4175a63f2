# `make deps`: Debian packages (tools/deps/debian-packages.txt) and the Python venv
# (tools/requirements.txt).  Idempotent; tools/deps/install.sh says what it does.
VENV := .venv
PY := $(VENV)/bin/python
DEPS_STAMP := $(VENV)/.deps-stamp
.PHONY: deps
deps: $(DEPS_STAMP)
$(DEPS_STAMP): tools/deps/debian-packages.txt tools/requirements.txt tools/deps/install.sh
	bash tools/deps/install.sh
	touch $@
