# tools/gaincheck: the sufficient stability conditions of the book's Chapter 5 modes for this arm
# (tools/gaincheck.py, docs/modes5.md §4), the default parameter sets tools/gaincheck/s*.gains,
# and the tool's tests (tests/tools/test_gaincheck.py, pytest, JUnit in $(BUILD)/junit).
.PHONY: test-gaincheck gaincheck
# check every default set (exit 1 names the violated condition)
gaincheck: | deps
	@for f in $(sort $(wildcard tools/gaincheck/s*.gains)); do $(PY) tools/gaincheck.py $$f || exit 1; done
test-gaincheck: | deps
	@mkdir -p $(BUILD)/junit
	$(PY) -m pytest -q -p no:cacheprovider tests/tools/test_gaincheck.py --junitxml=$(BUILD)/junit/gaincheck.xml \
	  -o junit_suite_name=gaincheck
TEST_TARGETS += test-gaincheck
