# tests/report: the session export (hil/run --export, docs/export.md), the HTML report in
# headless Chromium (docs/report.md "Plots and report.html"), `make help` against the makefiles
# and README.md, hil/run's --help / --analyze messages (issue 19).  One real session over the
# LCM tunnel (hil/scenarios/test/report-short.toml, about 6 s) shared by the tests.
.PHONY: test-report
test-report: $(BUILD)/bin/scara-fc $(BUILD)/bin/scara-plant | deps deps-report ## the export round trip, report.html in headless Chromium, make help, hil/run's messages
	@mkdir -p $(BUILD)/junit
	BUILD=$(BUILD) PYTHONPATH=$(CURDIR) $(PY) -m pytest -q -p no:cacheprovider tests/report \
	  --junitxml=$(BUILD)/junit/report.xml
TEST_TARGETS += test-report
