# hil/loopan: the force loop's frequency response (issue 14; docs/loop-analysis.md).
#
#   make bench-loop    the sweep: 9 configurations (q2 40/90/130 deg, normal -60/0/60 deg from
#                      radial) x aluminium, iron, wood, set-point and disturbance excitation, plus
#                      disk C on the nominal and the degraded plant; a table of measured vs model
#                      margins (figures, not a test). LOOP_OUT=DIR sets the folder;
#                      LOOP_PARAMS=k=v,... overrides firmware parameters in every session, e.g.
#                      the controller before the joint damping: LOOP_PARAMS=jd1=0,jd2=0,kp_v=1200
#   make test-loopan   hil.loopan's tests on synthetic signals (pytest; part of make test)
LOOP_OUT ?= sessions/loop-$(shell date -u +%Y%m%d-%H%M%S)
LOOP_PARAMS ?=

.PHONY: bench-loop test-loopan
bench-loop: deps
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.sweep --build $(BUILD) --out $(LOOP_OUT) --disturbance --params=$(LOOP_PARAMS)
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.sweep --build $(BUILD) --out $(LOOP_OUT)/disk-C --circle --disturbance --params=$(LOOP_PARAMS)
	PYTHONPATH=$(CURDIR) $(PY) -m hil.loopan.sweep --build $(BUILD) --out $(LOOP_OUT)/disk-C-degraded --circle \
	  --disturbance --plant-config hil/loopan/degraded-plant.cfg --tag=-degraded --params=$(LOOP_PARAMS)
BENCH_TARGETS += bench-loop

test-loopan: deps
	@mkdir -p $(BUILD)/junit
	PYTHONPATH=$(CURDIR) $(PY) -m pytest -q -p no:cacheprovider tests/loopan --junitxml=$(BUILD)/junit/loopan.xml
TEST_TARGETS += test-loopan
