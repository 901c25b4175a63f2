# `make help`: every target, one line each (tools/make_help.py reads the `##` annotations of
# every makefile make read, $(MAKEFILE_LIST)).  A target is annotated on its rule line
# (`name: prereqs ## what it does`) or on a `## name: what it does` line; the targets of the
# folders' module.mk fragments are annotated here, in one place.  Every .PHONY target must have
# one: tests/report/test_make_help.py fails naming a target without (and README.md's `make X`
# not in the list), so the list cannot drift.
.PHONY: help
# (python3 comes with `make deps`; before it, on a machine without python3, the raw annotations)
help: ## this list: every target, one line each
	@if command -v python3 >/dev/null 2>&1; then python3 tools/make_help.py $(MAKEFILE_LIST); \
	 else echo "Targets (raw annotations; python3 is not installed yet: make deps):"; \
	   sed -n -e 's/^## *\([A-Za-z0-9_.-]*\): */  \1  /p' -e 's/^\([A-Za-z0-9_.-]*\):.*## */  \1  /p' \
	     $(MAKEFILE_LIST) | sort; fi

## hil: the default HIL session (hil/scenarios/default.toml; HIL_SCENARIO=, HIL_OUT= override), prints where its report is
## hil-paper: the paper's suite A-F (paper/ and paper-default/ scenarios) and a summary table
## test-runner: the HIL runner's tests (tests/runner, pytest)
## bench-hil: the paper's suite ILC off / paper literal / path index, reps 1, 10, 50, into docs/hil-results.md (figures)
## hil-vcan: a HIL session on SocketCAN vcan0, natively or in the QEMU guest (docs/vcan.md)
## test-hil-vcan: issue 7's short session on vcan0 and over the LCM tunnel, compared bit for bit, in the guest
## test-vcan: the vcan tests through tools/vcan/run-on-vcan (natively or in the guest)
## bench-vcan: the guest's boot time, per-run overhead and CAN_RAW round trip (figures)
## vm: the vcan guest's kernel and initramfs under $(BUILD)/vm
## test-bus: the bus tests (tests/hil: codec vs cantools, transports, sessions over each transport)
## test-busload: the schedule's bus load from the DBC (fails above 60 %)
## bus-docs: regenerate the frame table of docs/bus.md from hil/bus/scara.dbc
## bench-bus: the bus's share of a lockstep tick over the LCM tunnel, and the bus load (figures)
## bench-hil-speed: lockstep speed, simulated / wall time, in process and over the LCM tunnel (figures)
## test-campaign: the campaign engine's tests (tests/campaign: local pool, localhost Dask, resume, rerun)
## bench-campaign: campaign throughput with 1 and 2 local workers and on a localhost Dask cluster (figures)
## bench-force-loop: issue 14's force loop: 12 workpieces x 2 controllers x nominal/degraded plant (48 sessions)
## campaign: run a campaign file (CAMPAIGN=hil/campaigns/smoke.toml, CAMPAIGN_OUT=, CAMPAIGN_ARGS=)
## test-loopan: the loop-analysis tools' tests on synthetic signals (pytest)
## bench-loop: the force loop's measured frequency response at 27 configurations and disk C (about 15 min)
## test-tune: the Optuna study's tests (tests/tune)
## tune: the Optuna study of the force loop's gains (TUNE_TRIALS=, TUNE_OUT=, TUNE_ARGS=); never in make test
## check-params-doc: fails when docs/parameters.md is not the table generated from firmware/params/params.csv
## update-params-doc: regenerate docs/parameters.md's table from firmware/params/params.csv
## test-ctl-determinism: the controller's output hash equal on the -O2, -O0 and ASan builds
## test-ctl-generators: the parameter and gain-schedule generators refuse bad tables and models
## bench-ctl: valgrind instructions per ctl_step, worst and median (figures)
## bench-ctl-m4: Cortex-M4 instructions per ctl_step under qemu-system-arm -icount (figures)
## bench-fix: instructions per call of each fixed-point function, x86-64 and Cortex-M4 (figures)
## bench-ilc: the ILC's figures of docs/ilc.md: lambda comparison, store capacity, instructions, M4 size
## bench-sim: the plant's step time (figures)
## test-sim: the plant's tests (tests/sim)
## test-sim-asan: the plant's tests under ASan + UBSan
## test-modes: closed-loop tests of the book's modes against a simulated 2R arm and wall
## test-gen-model: the tests of tools/gen_model.py
## test-model-vs-plant: the generated arm model against MuJoCo's inertia of the plant model
## bench-modes: valgrind instructions per mode step, one closed-loop run per scheme (figures)
## report-modes: the book's modes' report (tests/modes)
## report-compare: every controller mode on the same tasks in HIL, side by side (docs/comparison.md)
## compare-scenarios: rewrite hil/scenarios/modes/ from tools/compare/scenarios.py
## test-compare: the comparison report's parts: scenarios, figures of a synthetic session, ctl_replay
## gaincheck: the book's Chapter 5 gain conditions on every default set (exit 1 names the violated one)
## test-gaincheck: the gain-condition tool's tests (tests/tools/test_gaincheck.py)
## test-book-hil: the book's claimed properties, one short HIL session each (tests/book)
## test-cross: make cross checked: the image passes, each check fires, the emulator gives the host's bits
## fuzz-build: the libFuzzer harnesses of every parser that reads outside data (clang)
## fuzz: every fuzz harness for FUZZ_SECONDS each (FUZZ_TARGETS=, FUZZ_ARGS=; docs/fuzzing.md)
## test-fuzz-replay: every fuzz harness once over its committed corpus, and the scenario loader under Hypothesis
## lint: clang-tidy, cppcheck, clang-format and the core's source rules on every linted file (JUnit lint.xml)
## lint-checks: the lint checks alone, one stamp per file and tool (make lint runs them and writes the JUnit)
## format: apply .clang-format to the linted sources
## test-unit: the CMocka unit tests, host build
## test-unit-asan: the CMocka unit tests under ASan + UBSan
## test-unit-o0: the CMocka unit tests built at -O0
## cross: the Cortex-M4F images, checked: flash/RAM use printed; fails on heap, floating point, unbounded stack
## cross-image: the STM32F4-class Cortex-M4F image and its check (make cross runs it)
## deps-fuzz: clang 14 and libFuzzer's runtime (tools/deps/debian-fuzz.txt), for the fuzz targets only
## bench-rt-soak: a ~66 s real-time session at 1 kHz, SCHED_FIFO, with and without a CPU hog: misses, jitter, steal (docs/realtime.md)
