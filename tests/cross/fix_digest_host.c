/*
 * fix_digest_host.c — the host side of the emulator comparison: runs the port's step
 * (firmware/port/cortex-m/tick.c, the same file the target runs) for TICKS ticks and prints the
 * same report as the emulator image (tests/cross/qemu_report.c), then the fixed-point digest.
 * Usage: fix_digest_host TICKS
 *        fix_digest_host --reload CPU_HZ TICK_US   (port_systick_reload: the value, or "refused")
 */
#include <stdio.h>
#include <stdlib.h>

#include "fix_digest.h"
#include "port.h"

static port_state_t st;
static ctl_state_t ctl;

int main(int argc, char **argv)
{
    if (argc == 4 && argv[1][0] == '-') {
        uint32_t reload = 0xDEADBEEFU;
        if (port_systick_reload((uint32_t)strtoul(argv[2], NULL, 10), (int32_t)strtol(argv[3], NULL, 10),
                                &reload) != 0) {
            printf("refused 0x%08x\n", (unsigned)reload);
            return 1;
        }
        printf("reload %u\n", (unsigned)reload);
        return 0;
    }
    if (argc != 2) {
        fprintf(stderr, "usage: %s TICKS\n", argv[0]);
        return 2;
    }
    const unsigned long ticks = strtoul(argv[1], NULL, 10);
    const int rc = port_init(&st, &ctl);
    for (unsigned long i = 0; rc == 0 && i < ticks; ++i) {
        st.tick++; /* as SysTick_Handler does */
        port_tick(&st, &ctl);
    }
    printf("ticks 0x%08lx\nready 0x%08x\nsteps 0x%08x\nphase 0x%08x\nfault 0x%08x\n",
           rc == 0 ? ticks : 0UL, (unsigned)st.ready, (unsigned)st.max_steps,
           (unsigned)st.out.phase, (unsigned)st.out.fault);
    printf("status 0x%08x\ndrives 0x%08x\nouthash 0x%08x\n", (unsigned)st.out.status,
           (unsigned)st.out.drive_enable, (unsigned)st.out_hash);
    printf("digest 0x%08x\ndone\n", (unsigned)fix_digest(FIX_DIGEST_ROUNDS));
    return rc == 0 ? 0 : 1;
}
