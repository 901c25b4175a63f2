/*
 * g4_model.c — the register model's core: peripheral lookup, the write log (g4_model.h).
 */
#include "g4_model.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

g4_log_t g4_log[G4_LOG_MAX];
int g4_log_n;
unsigned long g4_model_reads;

#define MAX_PERIPH 16
static g4_periph_t *g_periph[MAX_PERIPH];
static int g_n;

void g4_model_reset(void)
{
    g_n = 0;
    g4_log_n = 0;
    g4_model_reads = 0;
}

void g4_model_add(g4_periph_t *p)
{
    if (g_n >= MAX_PERIPH) {
        fprintf(stderr, "g4_model: more than %d peripherals\n", MAX_PERIPH);
        abort();
    }
    g_periph[g_n++] = p;
}

static g4_periph_t *find(const volatile void *addr, uint32_t *off)
{
    const uintptr_t a = (uintptr_t)addr;
    for (int i = 0; i < g_n; ++i) {
        const uintptr_t b = (uintptr_t)g_periph[i]->base;
        if (a >= b && a + 4 <= b + g_periph[i]->size) {
            *off = (uint32_t)(a - b);
            return g_periph[i];
        }
    }
    fprintf(stderr, "g4_model: access at %p outside every modelled peripheral\n", addr);
    abort();
}

void g4_model_write(volatile uint32_t *reg, uint32_t value)
{
    uint32_t off = 0;
    g4_periph_t *p = find(reg, &off);
    if (g4_log_n < G4_LOG_MAX) {
        g4_log[g4_log_n++] = (g4_log_t){p->name, off, value};
    }
    uint32_t v = value;
    if (p->on_write != NULL) {
        p->on_write(p, off, *reg, &v);
    }
    *reg = v;
}

uint32_t g4_model_read(const volatile uint32_t *reg)
{
    uint32_t off = 0;
    g4_periph_t *p = find(reg, &off);
    g4_model_reads++;
    uint32_t v = *reg;
    if (p->on_read != NULL) {
        p->on_read(p, off, (volatile uint32_t *)(uintptr_t)reg, &v);
    }
    return v;
}

int g4_log_find(const char *periph, uint32_t off, uint32_t mask, uint32_t want, int from)
{
    for (int i = from < 0 ? 0 : from; i < g4_log_n; ++i) {
        if (strcmp(g4_log[i].periph, periph) == 0 && g4_log[i].off == off &&
            (g4_log[i].val & mask) == want) {
            return i;
        }
    }
    return -1;
}

int g4_log_count(const char *periph, uint32_t off)
{
    int n = 0;
    for (int i = 0; i < g4_log_n; ++i) {
        n += strcmp(g4_log[i].periph, periph) == 0 && g4_log[i].off == off;
    }
    return n;
}

void g4_log_dump(int from, int to)
{
    for (int i = from < 0 ? 0 : from; i < g4_log_n && i < to; ++i) {
        fprintf(stderr, "  %4d %-6s +0x%03X = 0x%08X\n", i, g4_log[i].periph, g4_log[i].off,
                g4_log[i].val);
    }
}
