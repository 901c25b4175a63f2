# firmware/facts: the controller's enumerated facts (phases, fault codes, modes), defined once in
# firmware/facts/*.csv (docs/facts.md) and generated from there:
#   $(BUILD)/gen/facts_gen.h   the enums and name look-ups (included by firmware/core/ctl.h, sup.h)
#   Python reads the tables itself (hil/facts.py), nothing to generate;
#   docs/facts.md and hil/lcm/telemetry_t.lcm carry generated blocks: check-facts fails when stale.
GEN_PY ?= python3
FACTS_TABLES := $(wildcard firmware/facts/*.csv)
FACTS_GEN_HDR := $(BUILD)/gen/facts_gen.h
FACTS_DOCS := docs/facts.md hil/lcm/telemetry_t.lcm
$(FACTS_GEN_HDR): $(FACTS_TABLES) tools/gen_facts.py hil/facts.py
	@mkdir -p $(BUILD)/gen
	$(GEN_PY) tools/gen_facts.py --out $@
	@touch $@
CORE_GEN_HDRS += $(FACTS_GEN_HDR)

.PHONY: check-facts update-facts
check-facts: ## fails when docs/facts.md or hil/lcm/telemetry_t.lcm differ from firmware/facts/*.csv
	$(GEN_PY) tools/gen_facts.py --check $(FACTS_DOCS)
update-facts: ## rewrite the generated blocks of docs/facts.md and hil/lcm/telemetry_t.lcm from firmware/facts/*.csv
	$(GEN_PY) tools/gen_facts.py --update $(FACTS_DOCS)
TEST_TARGETS += check-facts
