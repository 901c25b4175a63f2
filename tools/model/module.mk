# tools/model: the dynamics constants of the firmware's arm model (firmware/core/dyn.h), derived
# by tools/gen_model.py from the plant's own files, so the controller's model and the plant
# never drift apart (docs/modes.md §2):
#   sim/models/scara.xml  bodies' masses, COMs, inertias; joint armature and damping
#   sim/models/plant.cfg  drive defaults: gear ratio, rotor inertia, viscous friction (the plant
#                         parameters at their defaults; test-sim checks it against sim/params.cc)
# Output: $(BUILD)/gen/dyn_model_gen.h (dyn_model_default(), dyn_model_l2()).
DYN_MODEL_GEN_HDR := $(BUILD)/gen/dyn_model_gen.h
DYN_MODEL_SRCS := sim/models/scara.xml sim/models/plant.cfg
CORE_GEN_HDRS += $(DYN_MODEL_GEN_HDR)

$(DYN_MODEL_GEN_HDR): tools/gen_model.py $(DYN_MODEL_SRCS) | deps
	@mkdir -p $(@D)
	$(PY) tools/gen_model.py --mjcf sim/models/scara.xml --plant-defaults sim/models/plant.cfg --out $@
