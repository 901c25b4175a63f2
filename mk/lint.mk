# `make lint`: the core's rules on every file in LINT_SRCS (fragments append to it), part of
# `make test`.  Per file, with a stamp under $(BUILD)/lint so an unchanged file is not re-checked:
#   - clang-tidy with the checked-in .clang-tidy (warnings are errors);
#   - cppcheck (warning, style, performance, portability);
#   - clang-format --dry-run with the checked-in .clang-format (`make format` fixes it).
# Plus, for firmware/core and the generated core code: tools/cross/check_core_source.py (no
# float/double, no heap, only <stdint.h> <stddef.h> <stdbool.h> <string.h>, no writable globals).
# Fragments add headers to format-check with LINT_HDRS and stamps of their own checks with
# LINT_EXTRA_STAMPS (hil/bus/module.mk: the bus library's portable half under the core's rules).
LINT_DIR := $(BUILD)/lint
LINT_CPPFLAGS = -std=c11 -Ifirmware/core -I$(BUILD)/gen
CORE_HDRS := $(sort $(wildcard firmware/core/*.h))
CPPCHECK_FLAGS := --quiet --enable=warning,style,performance,portability --std=c11 \
  --error-exitcode=1 --inline-suppr --suppress=missingIncludeSystem \
  --template='{file}:{line}:{column}: {severity}: {message} [{id}]'

# deferred: fragments included before this file may still append to LINT_SRCS
LINT_FILES = $(sort $(LINT_SRCS))
LINT_FORMAT_FILES = $(sort $(filter-out $(BUILD)/%,$(LINT_SRCS) $(CORE_HDRS) $(LINT_HDRS)))
LINT_STAMPS = $(patsubst %,$(LINT_DIR)/%.tidy,$(LINT_FILES)) \
              $(patsubst %,$(LINT_DIR)/%.cppcheck,$(LINT_FILES)) \
              $(patsubst %,$(LINT_DIR)/%.format,$(LINT_FORMAT_FILES)) \
              $(LINT_DIR)/core-source.ok $(LINT_EXTRA_STAMPS)

$(LINT_DIR)/%.tidy: % .clang-tidy $(CORE_HDRS) $(CORE_GEN_HDRS)
	@mkdir -p $(@D)
	@echo "clang-tidy $<"
	@clang-tidy --quiet $< -- $(LINT_CPPFLAGS) && touch $@

$(LINT_DIR)/%.cppcheck: % $(CORE_HDRS) $(CORE_GEN_HDRS)
	@mkdir -p $(@D)
	@echo "cppcheck $<"
	@cppcheck $(CPPCHECK_FLAGS) -Ifirmware/core -I$(BUILD)/gen $< && touch $@

$(LINT_DIR)/%.format: % .clang-format
	@mkdir -p $(@D)
	@clang-format --dry-run -Werror $< || { echo "$<: not formatted as .clang-format says; run 'make format'" >&2; exit 1; }
	@touch $@

$(LINT_DIR)/core-source.ok: $(CORE_SRCS) $(CORE_HDRS) $(CORE_GEN_SRCS) $(CORE_GEN_HDRS) \
                            $(CORE_OBJS_host) tools/cross/check_core_source.py | deps
	@mkdir -p $(@D)
	@$(PY) tools/cross/check_core_source.py --include-dir firmware/core $(BUILD)/gen \
	  --src $(CORE_SRCS) $(CORE_HDRS) $(CORE_GEN_SRCS) $(CORE_GEN_HDRS) --obj $(CORE_OBJS_host)
	@touch $@

.PHONY: lint lint-checks format
lint-checks: $(LINT_STAMPS)

# Runs every check (-k), then writes $(BUILD)/junit/lint.xml (one test case per file and tool)
# so that the summary of `make test` counts lint failures too.
lint:
	@$(MAKE) --no-print-directory -k lint-checks; rc=$$?; mkdir -p $(BUILD)/junit; \
	  { echo '<?xml version="1.0" encoding="UTF-8"?>'; echo '<testsuites><testsuite name="lint">'; \
	    for s in $(LINT_STAMPS); do n=$${s#$(LINT_DIR)/}; \
	      if [ -f $$s ]; then echo "<testcase name=\"$$n\"/>"; \
	      else echo "<testcase name=\"$$n\"><failure message=\"see the make output\"/></testcase>"; fi; \
	    done; echo '</testsuite></testsuites>'; } > $(BUILD)/junit/lint.xml; \
	  if [ $$rc -ne 0 ]; then echo "lint: FAILED (see above; 'make format' fixes formatting)"; exit 1; fi; \
	  echo "lint: ok ($(words $(LINT_FILES)) file(s): clang-tidy, cppcheck, clang-format; core rules)"

format:
	clang-format -i $(LINT_FORMAT_FILES)

TEST_TARGETS += lint
