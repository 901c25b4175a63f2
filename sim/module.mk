# sim/: the MuJoCo 2.2 plant (C++17, Eigen).  Outputs:
#   $(BUILD)/sim/libplant.a        the plant library (sim/*.cc; sim/plant_node.cc is the bus node,
#                                  a program of its own, so it is not in the library)
#   $(BUILD)/sim/plant_info        parameter table / workpiece checker (sim/tools/plant_info.cc)
#   $(BUILD)/sim/bench_plant       benchmark (sim/tools/bench_plant.cc), `make bench-sim`
#   $(BUILD)/sim/tests/sim_tests   plant tests (tests/sim/*.cc), `make test-sim`
#   $(BUILD)/sim/tests/sim_tests_asan  the same under ASan + UBSan, `make test-sim-asan`
PLANT_SRCS := $(filter-out sim/plant_node.cc,$(sort $(wildcard sim/*.cc)))
PLANT_OBJS := $(patsubst %.cc,$(BUILD)/sim/obj/%.o,$(PLANT_SRCS))
PLANT_LIB := $(BUILD)/sim/libplant.a
PLANT_CXXFLAGS := $(CXX_STD) $(WARN) -O2 -g -MMD -MP -Isim -I/usr/include/eigen3 \
  -DPLANT_MODEL_DIR='"$(CURDIR)/sim/models"'
PLANT_LDLIBS := -lmujoco -lm
SIM_TEST_SRCS := $(sort $(wildcard tests/sim/*.cc))
SIM_TEST_OBJS := $(patsubst %.cc,$(BUILD)/sim/obj/%.o,$(SIM_TEST_SRCS))
SIM_TEST_BIN := $(BUILD)/sim/tests/sim_tests

$(BUILD)/sim/obj/%.o: %.cc
	@mkdir -p $(@D)
	$(CXX) $(PLANT_CXXFLAGS) -c $< -o $@
$(PLANT_LIB): $(PLANT_OBJS)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^
$(BUILD)/sim/plant_info: $(BUILD)/sim/obj/sim/tools/plant_info.o $(PLANT_LIB)
	$(CXX) -o $@ $^ $(PLANT_LDLIBS)
$(BUILD)/sim/bench_plant: $(BUILD)/sim/obj/sim/tools/bench_plant.o $(PLANT_LIB)
	$(CXX) -o $@ $^ $(PLANT_LDLIBS)
$(SIM_TEST_BIN): $(SIM_TEST_OBJS) $(PLANT_LIB)
	@mkdir -p $(@D)
	$(CXX) -o $@ $^ $(PLANT_LDLIBS)
# the same tests under ASan + UBSan (objects in $(BUILD)/sim/asan/)
SIM_ASAN_OBJS := $(patsubst %.cc,$(BUILD)/sim/asan/%.o,$(PLANT_SRCS) $(SIM_TEST_SRCS))
SIM_ASAN_BIN := $(BUILD)/sim/tests/sim_tests_asan
$(BUILD)/sim/asan/%.o: %.cc
	@mkdir -p $(@D)
	$(CXX) $(filter-out -O2,$(PLANT_CXXFLAGS)) -O1 $(SAN_FLAGS) -c $< -o $@
$(SIM_ASAN_BIN): $(SIM_ASAN_OBJS)
	@mkdir -p $(@D)
	$(CXX) $(SAN_FLAGS) -o $@ $^ $(PLANT_LDLIBS)
-include $(SIM_ASAN_OBJS:.o=.d)
-include $(PLANT_OBJS:.o=.d) $(SIM_TEST_OBJS:.o=.d) $(BUILD)/sim/obj/sim/tools/plant_info.d $(BUILD)/sim/obj/sim/tools/bench_plant.d

.PHONY: test-sim test-sim-asan bench-sim
# console output, JUnit XML in $(BUILD)/junit/sim.xml, a closing summary line; fails on failure
test-sim: $(SIM_TEST_BIN)
	@mkdir -p $(BUILD)/junit
	$(SIM_TEST_BIN) --junit $(BUILD)/junit/sim.xml
test-sim-asan: $(SIM_ASAN_BIN)
	@mkdir -p $(BUILD)/junit
	$(SIM_ASAN_BIN) --junit $(BUILD)/junit/sim-asan.xml
bench-sim: $(BUILD)/sim/bench_plant
	$(BUILD)/sim/bench_plant

ALL_TARGETS += $(PLANT_LIB) $(BUILD)/sim/plant_info $(BUILD)/sim/bench_plant $(SIM_TEST_BIN)
TEST_TARGETS += test-sim test-sim-asan
BENCH_TARGETS += bench-sim
