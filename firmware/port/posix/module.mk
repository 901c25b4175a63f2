# firmware/port/posix: the firmware as a Linux process, $(BUILD)/bin/scara-fc.
#   fw_node.c (transport, clock, files, command line and telemetry around the bus node of
#   firmware/node and ctl_step), main.c; params_file.c (ctl's) and ilc_file.c
#   (ilc's) are linked in; the transports and logs come from $(BUILD)/host/libhil.a.
FW_POSIX_SRCS := firmware/port/posix/fw_node.c firmware/port/posix/params_file.c \
                 firmware/port/posix/pil_link.c \
                 firmware/port/posix/ilc_file.c
FW_POSIX_OBJS := $(patsubst %.c,$(BUILD)/host/posix/%.o,$(FW_POSIX_SRCS))
FW_POSIX_CFLAGS := -std=gnu11 $(WARN) -O2 -g -MMD -MP -Ifirmware/core -Ifirmware/node -Ifirmware/port/posix \
                   -Ihil/transport -I$(BUILD)/gen -I$(BUILD)/gen/lcm
$(BUILD)/host/posix/%.o: %.c $(CORE_GEN_HDRS) $(HIL_LCM_H) $(HIL_GEN_CODEC)
	@mkdir -p $(@D)
	$(CC) $(FW_POSIX_CFLAGS) -c $< -o $@
$(BUILD)/bin/scara-fc: $(BUILD)/host/posix/firmware/port/posix/main.o $(FW_POSIX_OBJS) \
                       $(BUILD)/host/libhil.a $(BUILD)/host/libnode.a $(BUILD)/host/libcore.a
	@mkdir -p $(@D)
	$(CC) -o $@ $(filter %.o,$^) $(BUILD)/host/libhil.a $(BUILD)/host/libnode.a \
	  $(BUILD)/host/libcore.a -llcm -lpthread -lm
-include $(FW_POSIX_OBJS:.o=.d) $(BUILD)/host/posix/firmware/port/posix/main.d
ALL_TARGETS += $(BUILD)/bin/scara-fc
