/*
 * semihost.c — ARM semihosting calls (ARM DUI 0471, "Semihosting operations"):
 * SYS_WRITE0 (0x04) and SYS_EXIT_EXTENDED (0x20, any exit status).
 */
#include "semihost.h"

#define SYS_WRITE0 0x04U
#define SYS_EXIT_EXTENDED 0x20U
#define ADP_STOPPED_APPLICATION_EXIT 0x20026U

static uint32_t semihost_call(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void semihost_write0(const char *s)
{
    (void)semihost_call(SYS_WRITE0, s);
}

void semihost_write_hex(const char *label, uint32_t value)
{
    static const char digits[] = "0123456789abcdef";
    char buf[12];
    buf[0] = '0';
    buf[1] = 'x';
    for (unsigned i = 0; i < 8U; ++i) {
        buf[2U + i] = digits[(value >> (28U - 4U * i)) & 0xFU];
    }
    buf[10] = '\n';
    buf[11] = '\0';
    semihost_write0(label);
    semihost_write0(buf);
}

void semihost_exit(uint32_t status)
{
    const uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, status};
    (void)semihost_call(SYS_EXIT_EXTENDED, block);
    for (;;) {
    }
}
