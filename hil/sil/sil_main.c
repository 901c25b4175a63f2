/*
 * sil_main.c — scara-sil: the plant nodes and the firmware in one process (software in the
 * loop), normally on the in-process loopback bus.  The command line is the union of
 * scara-plant's and scara-fc's (docs/scenarios.md); each --fault goes to the node that sends
 * its frame.  The plant runs in a second thread; either side failing stops the other.
 */
#define _GNU_SOURCE
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "canmsg.h"
#include "fault_inject.h"
#include "fw_node.h"

int plant_node_main(int argc, char **argv, const char *const *foreign);
void plant_node_request_stop(void);

/* options with a value, by owner ("both" = common) */
static const char *const plant_only[] = {"--workpiece", "--workpiece-pose", "--start", "--elbow", "--sync-timeout-ms",
                                         "--plant-config", "--truth-log", "--publish-truth", NULL};
static const char *const fw_only[] = {"--params", "--repetitions", "--ilc-table",
                                      "--telemetry-log", "--publish", "--candump", "--log-epoch-us",
                                      "--rt-deadline-us", "--rep-timeout-s", "--max-ticks", "--wait-ms",
                                      "--mode", "--pil", "--pil-stats", NULL}; /* --rt-priority: both threads */
static const char *const embedded[] = {NULL}; /* non-NULL: no signal handlers of their own */

static int in_list(const char *a, const char *const *l)
{
    for (int i = 0; l[i]; i++) {
        if (strcmp(a, l[i]) == 0) {
            return 1;
        }
    }
    return 0;
}

typedef struct {
    int argc;
    char **argv;
    int rc;
} plant_arg_t;

static void *plant_thread(void *p)
{
    plant_arg_t *a = p;
    a->rc = plant_node_main(a->argc, a->argv, embedded);
    if (a->rc != 0) {
        fw_node_request_stop();
    }
    return NULL;
}

static void on_signal(int sig)
{
    (void)sig;
    fw_node_request_stop();
    plant_node_request_stop();
}

int main(int argc, char **argv)
{
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        printf("usage: scara-sil [scara-plant options] [scara-fc options]\n"
               "The plant nodes and the firmware in one process (use --transport loopback).\n"
               "Each --fault goes to the node that sends its frame. The options:\n\n");
        char *h[] = {argv[0], "--help", NULL};
        plant_node_main(2, h, embedded);
        printf("\n");
        fw_node_main(2, h, embedded);
        return 0;
    }
    char **pv = calloc((size_t)argc + 1, sizeof *pv), **fv = calloc((size_t)argc + 1, sizeof *fv);
    if (pv == NULL || fv == NULL) {
        fprintf(stderr, "scara-sil: out of memory\n");
        return 1;
    }
    int pc = 1, fc = 1;
    pv[0] = fv[0] = argv[0];
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (i + 1 >= argc || strncmp(a, "--", 2) != 0) {
            fprintf(stderr, "scara-sil: option %s needs a value (see --help)\n", a);
            return 2;
        }
        char *v = argv[i + 1];
        int to_plant = 1, to_fw = 1;
        if (in_list(a, plant_only)) {
            to_fw = 0;
        } else if (in_list(a, fw_only)) {
            to_plant = 0;
        } else if (strcmp(a, "--fault") == 0) {
            hil_fault_t f;
            char err[512];
            if (hil_fault_parse(v, &f, err, sizeof err) != 0) {
                fprintf(stderr, "scara-sil: --fault: %s\n", err);
                return 2;
            }
            const int ctl = strcmp(canmsg_info((uint32_t)canmsg_find(f.can_id))->sender,
                                   "Controller") == 0;
            to_plant = !ctl;
            to_fw = ctl;
        }
        if (to_plant) {
            pv[pc++] = argv[i];
            pv[pc++] = v;
        }
        if (to_fw) {
            fv[fc++] = argv[i];
            fv[fc++] = v;
        }
        i++;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    plant_arg_t pa = {pc, pv, 0};
    pthread_t th;
    if (pthread_create(&th, NULL, plant_thread, &pa) != 0) {
        fprintf(stderr, "scara-sil: cannot start the plant thread\n");
        return 1;
    }
    const int frc = fw_node_main(fc, fv, embedded);
    if (frc != 0) {
        plant_node_request_stop();
    }
    pthread_join(th, NULL);
    free(pv);
    free(fv);
    if (frc == 2 || pa.rc == 2) {
        return 2;
    }
    return frc != 0 ? frc : pa.rc;
}
