/*
 * qemu_report.c — the report of the emulator image (qemu-system-arm -M mps2-an386), parsed by
 * tests/cross/test_cross.py: the tick count, the placeholder tick's last outputs, and the
 * fixed-point digest (fix_digest.h), which the test compares with the host's.
 */
#include "fix_digest.h"
#include "semihost.h"

int semihost_report(const port_state_t *st)
{
    semihost_write_hex("ticks ", st->tick);
    semihost_write_hex("angle ", st->angle);
    semihost_write_hex("sin ", (uint32_t)st->sin_q30);
    semihost_write_hex("cos ", (uint32_t)st->cos_q30);
    semihost_write_hex("heading ", st->heading);
    semihost_write_hex("radius ", (uint32_t)st->radius_q24);
    semihost_write_hex("digest ", fix_digest(FIX_DIGEST_ROUNDS));
    semihost_write0("done\n");
    return 0;
}
