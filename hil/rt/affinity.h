/* affinity.h — the --cpu option of scara-fc and scara-plant: run this thread (and the threads it
 * starts afterwards, e.g. liblcm's receive thread) on one CPU.
 *
 * In lockstep the two processes hand the tick back and forth; with both on the same CPU a
 * hand-over is a context switch instead of a wake-up on another CPU, which on this machine's
 * virtual CPUs costs several times more (docs/bus.md, "Lockstep speed").  Not part of the
 * firmware core. */
#ifndef SCARA_HIL_AFFINITY_H
#define SCARA_HIL_AFFINITY_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* hil_parse_cpu: text → CPU number 0..1023; 0 on success, else -1 with a message naming the
 * text and what is expected. */
int hil_parse_cpu(const char *text, int *cpu, char *err, size_t errlen);

/* hil_pin_cpu: the calling thread to CPU cpu (sched_setaffinity).  0 on success, else -1 with a
 * message naming the CPU, the CPUs this process may use and the system's reason. */
int hil_pin_cpu(int cpu, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
