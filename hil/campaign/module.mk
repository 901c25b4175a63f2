# hil/campaign: campaigns of HIL sessions (python -m hil.campaign; docs/campaigns.md).
#
#   make test-campaign    the engine's tests (tests/campaign: oscillation metrics on synthetic data,
#                         bad campaign files, 4-session campaigns on the local pool and on a
#                         localhost Dask cluster, resume, rerun); JUnit in $(BUILD)/junit/campaign.xml
#   make bench-campaign   throughput: an 8-session campaign with 1 and 2 local workers and on a
#                         localhost Dask cluster (scheduler + 2 workers); sessions per minute and the
#                         engine's overhead (figures, never part of `make test`)
#   make bench-force-loop the force loop of issue 14: 12 workpieces x shipped/baseline controller on the
#                         nominal and the degraded plant (48 sessions), the targets met / not met
#   make campaign CAMPAIGN=hil/campaigns/smoke.toml [CAMPAIGN_OUT=dir] [CAMPAIGN_ARGS=--workers 2]
CAMPAIGN ?= hil/campaigns/smoke.toml
CAMPAIGN_OUT ?= sessions/campaign-$(basename $(notdir $(CAMPAIGN)))
CAMPAIGN_ARGS ?=
CAMPAIGN_BINS := $(BUILD)/bin/scara-sil $(BUILD)/bin/scara-plant $(BUILD)/bin/scara-fc $(BUILD)/sim/plant_info

.PHONY: test-campaign bench-campaign bench-force-loop bench-faults campaign
test-campaign: $(CAMPAIGN_BINS) | deps
	@mkdir -p $(BUILD)/junit
	BUILD=$(BUILD) PYTHONPATH=$(CURDIR) $(PY) -m pytest -q -p no:cacheprovider tests/campaign \
	  --junitxml=$(BUILD)/junit/campaign.xml

bench-campaign: $(CAMPAIGN_BINS) | deps
	PYTHONPATH=$(CURDIR) $(PY) -m hil.campaign.bench --build $(BUILD)

bench-force-loop: $(CAMPAIGN_BINS) | deps
	PYTHONPATH=$(CURDIR) $(PY) -m hil.campaign.forceloop --build $(BUILD)

# the fault campaign of issue 18 point 4 (hil/campaign/faults.py, docs/faults.md, docs/safety.md section 6)
bench-faults: $(CAMPAIGN_BINS) | deps ## issue 18's fault campaign: every fault kind x A-F x ILC on (186 short sessions, ~5 min on 2 workers), targets met / not met, into docs/faults.md
	PYTHONPATH=$(CURDIR) $(PY) -m hil.campaign.faults --build $(BUILD)

campaign: $(CAMPAIGN_BINS) | deps
	PYTHONPATH=$(CURDIR) $(PY) -m hil.campaign run $(CAMPAIGN) --out $(CAMPAIGN_OUT) --build $(BUILD) --no-build $(CAMPAIGN_ARGS)

TEST_TARGETS += test-campaign
BENCH_TARGETS += bench-campaign bench-force-loop bench-faults
