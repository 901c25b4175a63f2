# tools/qemu_prof: `make prof-pil`, the PIL's Cortex-M4 instructions per function on its worst
# ticks (a QEMU TCG plugin, tools/qemu_prof/qprof.c; docs/pil.md "Where the worst tick goes").
# Not in make test (a PIL session: minutes).
QPROF_SO := $(BUILD)/tools/qemu_prof/libqprof.so
$(QPROF_SO): tools/qemu_prof/qprof.c
	@mkdir -p $(@D)
	$(CC) -std=gnu11 -O2 -Wall -Wextra -Werror -shared -fPIC -o $@ $<

.PHONY: prof-pil
prof-pil: deps ## the PIL's instructions per function on its worst ticks (QEMU plugin; PIL_PROF_SCENARIO=; docs/pil.md)
	@$(MAKE) --no-print-directory gen && $(MAKE) --no-print-directory $(PIL_DEPS) $(QPROF_SO)
	$(PY) tools/qemu_prof/prof_pil.py --build $(BUILD) --plugin $(QPROF_SO) \
	  $(if $(PIL_PROF_SCENARIO),--scenario $(PIL_PROF_SCENARIO))
