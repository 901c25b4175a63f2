/*
 * fw_node.h — the firmware as a bus node on Linux: ctl_step around the CAN protocol of
 * hil/bus/scara.dbc (docs/bus.md), lockstep or real-time 1 kHz timing, parameter file, telemetry
 * log, candump log, E2E counters.  main.c is `return fw_node_main(argc, argv, NULL);`; the
 * software-in-the-loop program runs it in a thread next to the plant node.
 */
#ifndef SCARA_FW_NODE_H
#define SCARA_FW_NODE_H

#ifdef __cplusplus
extern "C" {
#endif

/* Runs the firmware process.  `foreign` (may be NULL) lists options of another program that
 * share the command line (SIL): each "--name" in it takes one value and is skipped.
 * Returns the exit status: 0 normal end, 1 failure, 2 bad command line or configuration. */
int fw_node_main(int argc, char **argv, const char *const *foreign);

/* Ask a running fw_node_main to end cleanly (signal-safe). */
void fw_node_request_stop(void);

#ifdef __cplusplus
}
#endif

#endif
