# firmware/facts: the controller's enumerated facts (phases, fault codes, modes), defined once in
# firmware/facts/*.csv (docs/facts.md) and generated from there:
#   $(BUILD)/gen/facts_gen.h   the enums and name look-ups (included by firmware/core/ctl.h, sup.h)
#   Python reads the tables itself (hil/facts.py), nothing to generate;
#   $(BUILD)/gen/telemetry_gen.h  the telemetry conversion table (firmware/facts/telemetry.csv;
#                                 included by firmware/port/posix/fw_telemetry.c)
#   docs/facts.md and hil/lcm/telemetry_t.lcm (the value comment and the whole struct telemetry_t)
#   carry generated blocks: check-facts fails when stale, or when fw_telemetry.c sets by hand
#   other members than those of format port.
GEN_PY ?= python3
FACTS_TABLES := $(wildcard firmware/facts/*.csv)
FACTS_GEN_HDR := $(BUILD)/gen/facts_gen.h
FACTS_DOCS := docs/facts.md hil/lcm/telemetry_t.lcm firmware/port/posix/fw_telemetry.c
$(FACTS_GEN_HDR): $(FACTS_TABLES) tools/gen_facts.py hil/facts.py
	@mkdir -p $(BUILD)/gen
	$(GEN_PY) tools/gen_facts.py --out $@
	@touch $@
CORE_GEN_HDRS += $(FACTS_GEN_HDR)
# the telemetry record's conversion table (firmware/facts/telemetry.csv), for the posix port
FACTS_TEL_HDR := $(BUILD)/gen/telemetry_gen.h
$(FACTS_TEL_HDR): firmware/facts/telemetry.csv tools/gen_facts.py hil/facts.py
	@mkdir -p $(BUILD)/gen
	$(GEN_PY) tools/gen_facts.py --telemetry-out $@
	@touch $@
GEN_HDRS += $(FACTS_TEL_HDR)

.PHONY: check-facts update-facts
check-facts: ## fails when docs/facts.md or hil/lcm/telemetry_t.lcm differ from firmware/facts/*.csv, or fw_telemetry.c sets other members by hand
	$(GEN_PY) tools/gen_facts.py --check $(FACTS_DOCS)
update-facts: ## rewrite the generated blocks of docs/facts.md and hil/lcm/telemetry_t.lcm (the struct too) from firmware/facts/*.csv
	$(GEN_PY) tools/gen_facts.py --update $(FACTS_DOCS)
TEST_TARGETS += check-facts
