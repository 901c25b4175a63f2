# firmware/port/posix: the firmware as a Linux process, $(BUILD)/bin/scara-fc.
#   fw_node.c (transport, clock, files and the session around the bus node of firmware/node
#   and ctl_step), fw_cli.c (the command line), fw_telemetry.c (the telemetry record),
#   main.c; params_file.c (ctl's) and ilc_file.c (ilc's) are linked in; the codec, E2E,
#   transports, bus log and fault injection come from the bus library (hil/bus: libbusio.a,
#   libbus.a; the LCM types from libhil.a), the real-time set-up from hil/rt (libhilrt.a).
#   (hil/bus/module.mk is read after this file: paths spelled out.)
FW_POSIX_SRCS := firmware/port/posix/fw_node.c firmware/port/posix/fw_cli.c \
                 firmware/port/posix/fw_telemetry.c firmware/port/posix/params_file.c \
                 firmware/port/posix/pil_link.c \
                 firmware/port/posix/ilc_file.c
FW_POSIX_OBJS := $(patsubst %.c,$(BUILD)/host/posix/%.o,$(FW_POSIX_SRCS))
FW_POSIX_CFLAGS := -std=gnu11 $(WARN) -O2 -g -MMD -MP -Ifirmware/core -Ifirmware/node -Ifirmware/port/posix \
                   -Ihil/bus -I$(BUILD)/gen/bus -Ihil/rt -I$(BUILD)/gen -I$(BUILD)/gen/lcm
$(BUILD)/host/posix/%.o: %.c $(CORE_GEN_HDRS) $(FACTS_TEL_HDR) $(HIL_LCM_H) $(BUS_GEN_CODEC)
	@mkdir -p $(@D)
	$(CC) $(FW_POSIX_CFLAGS) -c $< -o $@
FW_POSIX_LIBS := $(BUILD)/host/libhilrt.a $(BUILD)/host/libbusio.a $(BUILD)/host/libhil.a \
                 $(BUILD)/host/libnode.a $(BUILD)/host/libbus.a $(BUILD)/host/libcore.a
$(BUILD)/bin/scara-fc: $(BUILD)/host/posix/firmware/port/posix/main.o $(FW_POSIX_OBJS) \
                       $(FW_POSIX_LIBS)
	@mkdir -p $(@D)
	$(CC) -o $@ $(filter %.o,$^) $(FW_POSIX_LIBS) -llcm -lpthread -lm
-include $(FW_POSIX_OBJS:.o=.d) $(BUILD)/host/posix/firmware/port/posix/main.d
ALL_TARGETS += $(BUILD)/bin/scara-fc
