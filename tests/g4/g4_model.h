/*
 * g4_model.h — a register model of the STM32G474 peripherals for the host tests of
 * firmware/port/stm32g4 (built with -DG4_REG_MODEL: G4_RD/G4_WR/G4_FLASH_WR call into here).
 *
 * A peripheral is a register struct in host memory plus two hooks that emulate what the
 * hardware does to the bits the drivers wait on or depend on (acknowledge flags, busy flags,
 * write protection, write-1-to-clear). Every write is recorded in order, so a test checks the
 * register sequence against the reference manual's (g4_log_find).
 */
#ifndef SCARA_G4_MODEL_H
#define SCARA_G4_MODEL_H

#include <stddef.h>
#include <stdint.h>

typedef struct g4_periph g4_periph_t;
/* *val holds the written value; the hook may change what is stored (old = the stored value) */
typedef void (*g4_on_write_t)(g4_periph_t *p, uint32_t off, uint32_t old, uint32_t *val);
/* *val holds the stored value; the hook may change what the read returns / what is stored */
typedef void (*g4_on_read_t)(g4_periph_t *p, uint32_t off, volatile uint32_t *reg, uint32_t *val);

struct g4_periph {
    const char *name;
    volatile void *base;
    size_t size;
    g4_on_write_t on_write;
    g4_on_read_t on_read;
    void *ctx;
};

typedef struct {
    const char *periph;
    uint32_t off;
    uint32_t val; /* the value written (before the hook) */
} g4_log_t;

#define G4_LOG_MAX 200000
extern g4_log_t g4_log[G4_LOG_MAX];
extern int g4_log_n;
extern unsigned long g4_model_reads;

void g4_model_reset(void);
void g4_model_add(g4_periph_t *p);
/* index of the first write to periph/off at or after `from` with (val & mask) == want, else -1 */
int g4_log_find(const char *periph, uint32_t off, uint32_t mask, uint32_t want, int from);
/* writes to periph/off (any value) */
int g4_log_count(const char *periph, uint32_t off);
/* print the log (for a failing test) */
void g4_log_dump(int from, int to);

#endif /* SCARA_G4_MODEL_H */
