# hil/loopan: the force loop's frequency response (issue 14; docs/loop-analysis.md).
#
#   make bench-loop    the sweep: 9 configurations (q2 40/90/130 deg, normal -60/0/60 deg from
#                      radial) x aluminium, iron, wood, set-point and disturbance excitation
#                      (0.98-60 Hz), plus disk C on the nominal and the degraded plant; then the
#                      set-point sessions again in the high band (60-250 Hz, DIR/hf), the walls
#                      without excitation (self-excited oscillation, DIR/quiet) and the tables of
#                      docs/loop-analysis.md (python -m hil.loopan.tables; figures, not a test).
#                      114 sessions, about 15 min on the shared machine. LOOP_OUT=DIR sets the
#                      folder; LOOP_PARAMS=k=v,... overrides firmware parameters in every session,
#                      e.g. the controller before the joint damping: LOOP_PARAMS=jd1=0,jd2=0,kp_v=1200
#   make test-loopan   hil.loopan's tests on synthetic signals (pytest; part of make test)
LOOP_OUT ?= sessions/loop-$(shell date -u +%Y%m%d-%H%M%S)
LOOP_PARAMS ?=
comma := ,

.PHONY: bench-loop test-loopan
bench-loop: deps
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.sweep --build $(BUILD) --out $(LOOP_OUT) --disturbance --params=$(LOOP_PARAMS)
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.sweep --build $(BUILD) --out $(LOOP_OUT)/disk-C --circle --disturbance --params=$(LOOP_PARAMS)
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.sweep --build $(BUILD) --out $(LOOP_OUT)/disk-C-degraded --circle \
	  --disturbance --plant-config hil/loopan/degraded-plant.cfg --tag=-degraded --params=$(LOOP_PARAMS)
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.sweep --build $(BUILD) --out $(LOOP_OUT)/hf --tag=-hf \
	  --params=$(LOOP_PARAMS)$(if $(LOOP_PARAMS),$(comma))exc_f0=60,exc_f1=250
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.sweep --build $(BUILD) --out $(LOOP_OUT)/hf/disk-C --circle --tag=-hf \
	  --params=$(LOOP_PARAMS)$(if $(LOOP_PARAMS),$(comma))exc_f0=60,exc_f1=250
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.sweep --build $(BUILD) --out $(LOOP_OUT)/hf/disk-C-degraded --circle \
	  --plant-config hil/loopan/degraded-plant.cfg --tag=-degraded-hf \
	  --params=$(LOOP_PARAMS)$(if $(LOOP_PARAMS),$(comma))exc_f0=60,exc_f1=250
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.sweep --build $(BUILD) --out $(LOOP_OUT)/quiet --no-excitation \
	  --params=$(LOOP_PARAMS)
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.tables $(LOOP_OUT) | tee $(LOOP_OUT)/tables.md
BENCH_TARGETS += bench-loop

test-loopan: deps
	@mkdir -p $(BUILD)/junit
	PYTHONPATH=$(CURDIR) $(PY) -m pytest -q -p no:cacheprovider tests/loopan --junitxml=$(BUILD)/junit/loopan.xml
TEST_TARGETS += test-loopan
