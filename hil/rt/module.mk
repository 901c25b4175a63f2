# hil/rt: the real-time helpers of the host processes (docs/realtime.md): rtsched.c (SCHED_FIFO,
# locked memory, the CPU, wake-up latency statistics) and affinity.c (--cpu N).  Not bus: they
# set up a process, whatever it talks to.  rtsched.c sizes the bus log's writer ring
# (hil/bus/logwriter.h): this library is linked before $(BUILD)/host/libbusio.a.
#
#   $(BUILD)/host/libhilrt.a
HIL_RT_SRCS := $(sort $(wildcard hil/rt/*.c))
HIL_RT_CFLAGS := -std=gnu11 $(WARN) -O2 -g -Ihil/rt -Ihil/bus -MMD -MP
HIL_RT_OBJS := $(patsubst hil/rt/%.c,$(BUILD)/host/hilrt/%.o,$(HIL_RT_SRCS))
$(HIL_RT_OBJS): $(BUILD)/host/hilrt/%.o: hil/rt/%.c
	@mkdir -p $(@D)
	$(CC) $(HIL_RT_CFLAGS) -c $< -o $@
$(BUILD)/host/libhilrt.a: $(HIL_RT_OBJS)
	rm -f $@ && ar rcs $@ $^
-include $(HIL_RT_OBJS:.o=.d)
ALL_TARGETS += $(BUILD)/host/libhilrt.a
