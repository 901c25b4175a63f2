/*
 * fix_digest_host.c — prints the host's fixed-point digest and the placeholder tick's outputs
 * after N ticks (same code as the emulator image), in the emulator report's format.
 * Usage: fix_digest_host TICKS
 */
#include <stdio.h>
#include <stdlib.h>

#include "fix.h"
#include "fix_digest.h"
#include "port.h"

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s TICKS\n", argv[0]);
        return 2;
    }
    const unsigned long ticks = strtoul(argv[1], NULL, 10);
    port_state_t st = {0};
    for (unsigned long i = 0; i < ticks; ++i) {
        st.tick++;
        port_tick(&st); /* firmware/port/cortex-m/tick.c, as SysTick_Handler does */
    }
    printf("ticks 0x%08lx\nangle 0x%08x\nsin 0x%08x\ncos 0x%08x\nheading 0x%08x\nradius 0x%08x\n",
           (unsigned long)st.tick, (unsigned)st.angle, (unsigned)st.sin_q30, (unsigned)st.cos_q30,
           (unsigned)st.heading, (unsigned)st.radius_q24);
    printf("digest 0x%08x\ndone\n", (unsigned)fix_digest(FIX_DIGEST_ROUNDS));
    return 0;
}
