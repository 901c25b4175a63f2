/* params_file.c — plain-text parameter file loader (see params_file.h). */
#define _POSIX_C_SOURCE 200809L
#include "params_file.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl.h"

#define LINE_MAX_LEN 512

static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
    if (err == NULL || errlen == 0U) {
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    (void)vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

static double scale_of(const param_meta_t *m)
{
    switch (m->kind) {
    case PARAM_KIND_Q: return ldexp(1.0, m->frac_bits);
    case PARAM_KIND_ANGLE: return ldexp(1.0, 31) / 180.0;
    case PARAM_KIND_INT:
    case PARAM_KIND_BOOL:
    default: return 1.0;
    }
}

static int format_value(unsigned id, int32_t stored, char *buf, size_t len, int digits)
{
    const param_meta_t *m = params_meta(id);
    if (m == NULL) {
        return snprintf(buf, len, "?");
    }
    if (m->kind == PARAM_KIND_INT || m->kind == PARAM_KIND_BOOL) {
        return snprintf(buf, len, "%ld", (long)stored);
    }
    /* 12 significant digits: < 0.01 LSB of any stored format, so the text converts back to the
     * same stored value */
    return snprintf(buf, len, "%.*g", digits, (double)stored / scale_of(m));
}

int params_format_value(unsigned id, int32_t stored, char *buf, size_t len)
{
    return format_value(id, stored, buf, len, 12);
}

static char *trim(char *s)
{
    while (*s != '\0' && isspace((unsigned char)*s)) {
        s++;
    }
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1])) {
        *--e = '\0';
    }
    return s;
}

/* A decimal number: [+-] digits [. digits] [e|E [+-] digits], at least one digit before the
 * exponent. strtod alone would also read hexadecimal ("0x14" = 20), "inf" and "nan". */
static int is_decimal(const char *t)
{
    size_t i = 0U;
    size_t digits = 0U;
    if (t[i] == '+' || t[i] == '-') {
        i++;
    }
    while (isdigit((unsigned char)t[i])) {
        i++;
        digits++;
    }
    if (t[i] == '.') {
        i++;
        while (isdigit((unsigned char)t[i])) {
            i++;
            digits++;
        }
    }
    if (digits == 0U) {
        return 0;
    }
    if (t[i] == 'e' || t[i] == 'E') {
        i++;
        if (t[i] == '+' || t[i] == '-') {
            i++;
        }
        if (!isdigit((unsigned char)t[i])) {
            return 0;
        }
        while (isdigit((unsigned char)t[i])) {
            i++;
        }
    }
    return t[i] == '\0';
}

/* Text → stored value; returns NULL on success or a static reason. */
static const char *convert(const param_meta_t *m, const char *text, int32_t *out)
{
    if (m->kind == PARAM_KIND_BOOL) {
        if (strcmp(text, "true") == 0) {
            *out = 1;
            return NULL;
        }
        if (strcmp(text, "false") == 0) {
            *out = 0;
            return NULL;
        }
    }
    if (!is_decimal(text)) {
        return (m->kind == PARAM_KIND_BOOL) ? "is not 0, 1, true or false"
                                            : "is not a number (decimal only: digits, an optional "
                                              "point and exponent; no hexadecimal, inf or nan)";
    }
    errno = 0;
    char *end = NULL;
    const double v = strtod(text, &end);
    if (end == text || *end != '\0') {
        return (m->kind == PARAM_KIND_BOOL) ? "is not 0, 1, true or false" : "is not a number";
    }
    if (errno == ERANGE || !isfinite(v)) {
        return "is not a finite number";
    }
    if ((m->kind == PARAM_KIND_INT || m->kind == PARAM_KIND_BOOL) && v != floor(v)) {
        return (m->kind == PARAM_KIND_BOOL) ? "is not 0, 1, true or false" : "is not an integer";
    }
    const double x = v * scale_of(m);
    /* round to nearest, ties away from zero (as the generator) */
    const double r = (x >= 0.0) ? floor(x + 0.5) : -floor(-x + 0.5);
    if (m->kind == PARAM_KIND_ANGLE && r == 2147483648.0) {
        *out = INT32_MAX; /* +180° is stored as the largest angle below it */
    } else if (r > (double)INT32_MAX || r < (double)INT32_MIN) {
        return "out of range";
    } else {
        *out = (int32_t)r;
    }
    if (*out < m->min || *out > m->max) {
        return "out of range";
    }
    return NULL;
}

int params_text_load(const char *text, const char *name, params_t *p, char *err, size_t errlen)
{
    params_t copy = *p;
    unsigned line_of[PARAM_COUNT];
    memset(line_of, 0, sizeof line_of);
    unsigned lineno = 0U;
    const char *s = text;
    while (*s != '\0') {
        lineno++;
        const char *nl = strchr(s, '\n');
        const size_t n = (nl != NULL) ? (size_t)(nl - s) : strlen(s);
        if (n >= LINE_MAX_LEN) {
            set_err(err, errlen, "%s:%u: line longer than %d characters", name, lineno,
                    LINE_MAX_LEN - 1);
            return -1;
        }
        char buf[LINE_MAX_LEN];
        memcpy(buf, s, n);
        buf[n] = '\0';
        s += n + ((nl != NULL) ? 1U : 0U);
        char *hash = strchr(buf, '#');
        if (hash != NULL) {
            *hash = '\0';
        }
        char *l = trim(buf);
        if (*l == '\0') {
            continue;
        }
        char *eq = strchr(l, '=');
        if (eq == NULL) {
            set_err(err, errlen, "%s:%u: expected 'name = value', got '%s'", name, lineno, l);
            return -1;
        }
        *eq = '\0';
        char *key = trim(l);
        char *val = trim(eq + 1);
        if (*key == '\0' || *val == '\0') {
            set_err(err, errlen, "%s:%u: expected 'name = value', got '%s=%s'", name, lineno, key,
                    val);
            return -1;
        }
        const int id = params_find(key);
        if (id < 0) {
            set_err(err, errlen, "%s:%u: unknown parameter '%s' (docs/parameters.md lists them)",
                    name, lineno, key);
            return -1;
        }
        const param_meta_t *m = params_meta((unsigned)id);
        if (line_of[id] != 0U) {
            set_err(err, errlen, "%s:%u: parameter '%s' given twice (first on line %u)", name,
                    lineno, key, line_of[id]);
            return -1;
        }
        line_of[id] = lineno;
        int32_t stored = 0;
        const char *why = convert(m, val, &stored);
        if (why != NULL) {
            if (m->kind == PARAM_KIND_BOOL) {
                set_err(err, errlen, "%s:%u: parameter '%s': value '%s' %s", name, lineno, key, val,
                        why);
            } else {
                set_err(err, errlen, "%s:%u: parameter '%s': value '%s' %s; allowed: %s%s .. %s %s",
                        name, lineno, key, val, why, (m->kind == PARAM_KIND_INT) ? "integer " : "",
                        m->min_txt, m->max_txt, m->unit);
            }
            return -1;
        }
        params_set(&copy, (unsigned)id, stored);
    }
    ctl_config_t cfg;
    ctl_cfg_error_t ce;
    if (ctl_config_from_params(&copy, &cfg, &ce) != 0) {
        char v1[48];
        (void)format_value((unsigned)ce.param, params_get(&copy, (unsigned)ce.param), v1, sizeof v1,
                           7);
        const param_meta_t *m1 = params_meta((unsigned)ce.param);
        const unsigned l1 = (ce.param >= 0) ? line_of[ce.param] : 0U;
        char where1[32] = "default";
        if (l1 != 0U) {
            (void)snprintf(where1, sizeof where1, "line %u", l1);
        }
        if (ce.param2 >= 0) {
            const param_meta_t *m2 = params_meta((unsigned)ce.param2);
            char v2[48];
            (void)format_value((unsigned)ce.param2, params_get(&copy, (unsigned)ce.param2), v2,
                               sizeof v2, 7);
            const unsigned l2 = line_of[ce.param2];
            char where2[32] = "default";
            if (l2 != 0U) {
                (void)snprintf(where2, sizeof where2, "line %u", l2);
            }
            set_err(err, errlen, "%s: parameter '%s' = %s %s (%s) with '%s' = %s %s (%s): %s", name,
                    m1->name, v1, m1->unit, where1, m2->name, v2, m2->unit, where2, ce.reason);
        } else {
            set_err(err, errlen, "%s: parameter '%s' = %s %s (%s): %s", name, m1->name, v1,
                    m1->unit, where1, ce.reason);
        }
        return -1;
    }
    *p = copy;
    return 0;
}

int params_file_load(const char *path, params_t *p, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        set_err(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    /* parameter files are small: read it whole (bounded) */
    enum { MAX_FILE = 1 << 20 };
    char *text = malloc(MAX_FILE + 1);
    if (text == NULL) {
        (void)fclose(f);
        set_err(err, errlen, "%s: out of memory", path);
        return -1;
    }
    const size_t n = fread(text, 1, MAX_FILE + 1, f);
    const int rerr = ferror(f);
    (void)fclose(f);
    if (rerr != 0) {
        free(text);
        set_err(err, errlen, "%s: read error", path);
        return -1;
    }
    if (n > MAX_FILE) {
        free(text);
        set_err(err, errlen, "%s: larger than %d bytes: not a parameter file", path, MAX_FILE);
        return -1;
    }
    if (memchr(text, '\0', n) != NULL) {
        free(text);
        set_err(err, errlen, "%s: contains a NUL byte: not a text file", path);
        return -1;
    }
    text[n] = '\0';
    const int rc = params_text_load(text, path, p, err, errlen);
    free(text);
    return rc;
}

int params_file_save(const char *path, const params_t *p, char *err, size_t errlen)
{
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        set_err(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    (void)fprintf(f, "# scara-fc controller parameters (docs/parameters.md)\n");
    for (unsigned i = 0; i < (unsigned)PARAM_COUNT; i++) {
        const param_meta_t *m = params_meta(i);
        char v[48];
        (void)params_format_value(i, params_get(p, i), v, sizeof v);
        (void)fprintf(f, "%s = %s  # [%s] %s .. %s\n", m->name, v, m->unit, m->min_txt, m->max_txt);
    }
    if (fclose(f) != 0) {
        set_err(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}
