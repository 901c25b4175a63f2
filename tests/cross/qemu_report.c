/*
 * qemu_report.c — the report of the emulator image (qemu-system-arm -M mps2-an386), parsed by
 * tests/cross/test_cross.py: the tick count, what the control core did (phase, fault, a hash
 * of every step's outputs) and the fixed-point digest (fix_digest.h); the test compares all of
 * it with the host's (tests/cross/fix_digest_host.c).
 */
#include "fix_digest.h"
#include "semihost.h"

int semihost_report(const port_state_t *st)
{
    semihost_write_hex("ticks ", st->tick);
    semihost_write_hex("ready ", (uint32_t)st->ready);
    semihost_write_hex("steps ", st->max_steps);
    semihost_write_hex("phase ", st->out.phase);
    semihost_write_hex("fault ", st->out.fault);
    semihost_write_hex("status ", st->out.status);
    semihost_write_hex("drives ", st->out.drive_enable);
    semihost_write_hex("outhash ", st->out_hash);
    semihost_write_hex("tickus ", (uint32_t)st->params.tick_us);
    semihost_write_hex("reload ", st->systick_reload);
    semihost_write_hex("digest ", fix_digest(FIX_DIGEST_ROUNDS));
    semihost_write0("done\n");
    return st->ready ? 0 : 1;
}
