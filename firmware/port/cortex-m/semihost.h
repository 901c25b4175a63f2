/*
 * semihost.h — ARM semihosting (debugger / emulator I/O through `bkpt 0xab`). Only for the
 * emulator image: on a real board without a debugger attached, bkpt would stop the CPU.
 */
#ifndef SCARA_SEMIHOST_H
#define SCARA_SEMIHOST_H

#include <stdint.h>

#include "port.h"

/* write a NUL-terminated string to the host's console (QEMU: stderr) */
void semihost_write0(const char *s);
/* write "<label><value as 0x%08x>\n" */
void semihost_write_hex(const char *label, uint32_t value);
/* end the emulation with an exit status (SYS_EXIT_EXTENDED) */
void semihost_exit(uint32_t status) __attribute__((noreturn));

/* Defined by the emulator test (tests/cross/qemu_report.c): prints the results of the run and
 * returns the exit status; main then calls semihost_exit with it. */
int semihost_report(const port_state_t *st);

#endif /* SCARA_SEMIHOST_H */
