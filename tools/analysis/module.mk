# tools/analysis: `python -m tools.analysis` (docs/analysis.md), the session analyses that were
# the lab scripts of tools/tuning; its tests run a real lockstep session (tests/tools/test_analysis.py).
.PHONY: test-analysis
test-analysis: deps ## tools.analysis on a real session (RMS = the report's, each command, bad input)
	@mkdir -p $(BUILD)/junit
	BUILD=$(BUILD) $(PY) -m pytest -q -p no:cacheprovider tests/tools/test_analysis.py \
	  --junitxml=$(BUILD)/junit/analysis.xml -o junit_suite_name=analysis
TEST_TARGETS += test-analysis
