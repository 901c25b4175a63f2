# mk/live.mk — the live view and the session video (docs/live-view.md).
#
#   make spy                   lcm-spy with the project's LCM types, on LIVE_URL
#   make live-plot             the matplotlib live plot (force, set-point, error), on LIVE_URL
#   make viewer [SESSION=DIR | WORKPIECE=A..F|FILE]   mujoco-simulate on the scene (installs it)
#   make replay SESSION=DIR    the session's ground truth in MuJoCo's viewer window
#   make follow SESSION=DIR    a running session (hil/run --live) live in that window
#   make video SESSION=DIR     the same as a video file in DIR (VIDEO=video.mp4, FPS=30)
# A session publishes on LIVE_URL when run with `hil/run SCENARIO --live` (opt-in).
LIVE_URL ?= udpm://239.255.76.67:7667?ttl=0
WORKPIECE ?= C
VIDEO ?= video.mp4
FPS ?= 30
# the lcm-spy jars of the venv's lcm wheel (lcm.jar, jchart2d and its dependencies); Debian's
# lcm-spy (liblcm-bin 1.3.1) does not start on Java 17 (-Xincgc) and has no lcm.jar without liblcm-java
LCM_JAVA_DIR = $(shell $(PY) -c 'import lcm, os; print(os.path.realpath(os.path.join(os.path.dirname(lcm.__file__), "..", "share", "java")))')
SPY_JAR := $(BUILD)/gen/java/scara_lcm_types.jar
LIVE_STAMP := $(VENV)/.deps-live-stamp

.PHONY: deps-live spy-jar spy live-plot viewer replay follow video test-live
deps-live: $(LIVE_STAMP) ## Java, Xvfb, ffmpeg, OSMesa: lcm-spy's types jar, the live view's tests, the session video
$(LIVE_STAMP): tools/deps/debian-live.txt tools/deps/install.sh | $(DEPS_STAMP)
	bash tools/deps/install.sh --no-venv tools/deps/debian-live.txt
	touch $@

# lcm-gen --java of hil/lcm/*.lcm, compiled against the lcm.jar lcm-spy runs with
$(SPY_JAR): $(HIL_LCM_TYPES) | $(LIVE_STAMP)
	@rm -rf $(BUILD)/gen/java/src $(BUILD)/gen/java/classes
	@mkdir -p $(BUILD)/gen/java/src $(BUILD)/gen/java/classes
	$(LCM_GEN) --java --jpath $(BUILD)/gen/java/src $(HIL_LCM_TYPES)
	javac -nowarn -encoding UTF-8 -cp $(LCM_JAVA_DIR)/lcm.jar -d $(BUILD)/gen/java/classes \
	  $$(find $(BUILD)/gen/java/src -name '*.java' | sort)
	jar cf $@.tmp -C $(BUILD)/gen/java/classes . && mv $@.tmp $@
spy-jar: $(SPY_JAR) ## the Java types jar of hil/lcm/*.lcm for lcm-spy (BUILD/gen/java/scara_lcm_types.jar)

spy: $(SPY_JAR) ## lcm-spy with the project's types on LIVE_URL (hil/run --live's default; needs a display)
	@[ -n "$$DISPLAY" ] || { echo "spy: no DISPLAY: lcm-spy is a window (ssh -X, or xvfb-run make spy)" >&2; exit 2; }
	CLASSPATH=$(abspath $(SPY_JAR)) $(VENV)/bin/lcm-spy --lcm-url='$(LIVE_URL)'

live-plot: | $(LIVE_STAMP) ## live plot of force, set-point and error on LIVE_URL, without Java (matplotlib window)
	$(PY) -m tools.liveview.liveplot --url '$(LIVE_URL)'

viewer: $(BUILD)/sim/plant_info ## mujoco-simulate (installed if missing) on SESSION=DIR's scene or WORKPIECE=A..F|FILE's (C)
	bash tools/deps/install.sh --no-venv tools/deps/debian-viewer.txt
	@[ -n "$$DISPLAY" ] || { echo "viewer: no DISPLAY: mujoco-simulate is a window (ssh -X; headless: make video)" >&2; exit 2; }
	@mkdir -p $(BUILD)/viewer
	$(if $(SESSION),$(PY) -m tools.liveview.replay '$(SESSION)' --build $(BUILD) --print-scene,$(BUILD)/sim/plant_info --scene '$(WORKPIECE)') > $(BUILD)/viewer/scene.xml
	mujoco-simulate $(BUILD)/viewer/scene.xml

replay: $(BUILD)/sim/plant_info | $(DEPS_STAMP) ## SESSION=DIR: its ground truth in MuJoCo's viewer window (Python bindings)
	@[ -n "$(SESSION)" ] || { echo "replay: SESSION=DIR (a hil/run session folder) is required" >&2; exit 2; }
	$(PY) -m tools.liveview.replay '$(SESSION)' --build $(BUILD) --window

follow: $(BUILD)/sim/plant_info | $(DEPS_STAMP) ## SESSION=DIR: follow it live in MuJoCo's viewer window while it runs with hil/run --live (LIVE_URL)
	@[ -n "$(SESSION)" ] || { echo "follow: SESSION=DIR (the folder hil/run --out writes) is required" >&2; exit 2; }
	$(PY) -m tools.liveview.replay '$(SESSION)' --build $(BUILD) --follow '$(LIVE_URL)'

video: $(BUILD)/sim/plant_info | $(LIVE_STAMP) ## SESSION=DIR: its ground truth rendered off-screen to DIR/video.mp4 (VIDEO=name.mp4|.gif, FPS=30)
	@[ -n "$(SESSION)" ] || { echo "video: SESSION=DIR (a hil/run session folder) is required" >&2; exit 2; }
	$(PY) -m tools.liveview.replay '$(SESSION)' --build $(BUILD) --out '$(VIDEO)' --fps $(FPS)

# tests/live: lcm-spy under Xvfb decodes a live session, the live plot, the video's frame count,
# every MJCF loads in stock MuJoCo 2.2 (scara-fc: hil/run checks the parameters with it)
test-live: $(SPY_JAR) $(BUILD)/bin/scara-sil $(BUILD)/bin/scara-fc $(BUILD)/sim/plant_info | $(LIVE_STAMP) ## the live view's tests (lcm-spy under Xvfb, live plot, video, MJCF loads)
	@mkdir -p $(BUILD)/junit
	BUILD=$(BUILD) LCM_JAVA_DIR=$(LCM_JAVA_DIR) SPY_JAR=$(abspath $(SPY_JAR)) \
	  $(PY) tests/hil/run_tests.py --junit $(BUILD)/junit/live.xml tests/live
TEST_TARGETS += test-live
