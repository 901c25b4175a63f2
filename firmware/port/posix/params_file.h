/*
 * params_file.h — the plain-text parameter file of the firmware process (posix port).
 *
 * Format: one `name = value` per line, value in the parameter's physical unit as listed in
 * docs/parameters.md (angles in degrees, booleans 0/1/true/false); `#` starts a comment; blank
 * lines are ignored. A file may set any subset of the parameters; the others keep the values
 * they had (the defaults, or an earlier file).
 *
 * All or nothing: the file is parsed into a copy, every value is checked against the parameter
 * table (generated from firmware/params/params.csv) and then the whole set against the
 * controller's cross-checks (ctl_config_from_params); only when everything is valid is the copy
 * stored. An error message names the file, the line, the parameter, the value and what was
 * allowed, e.g.
 *   run.params:12: parameter 'fn_set': value 75 out of range [0, 60] N
 */
#ifndef SCARA_PARAMS_FILE_H
#define SCARA_PARAMS_FILE_H

#include <stddef.h>

#include "params_gen.h"

/* Load `path` on top of *p. Returns 0, or −1 with a one-line message in err (errlen ≥ 1) and
 * *p unchanged. */
int params_file_load(const char *path, params_t *p, char *err, size_t errlen);

/* The same for text in memory; `name` stands for the file name in messages. */
int params_text_load(const char *text, const char *name, params_t *p, char *err, size_t errlen);

/* The stored value of parameter `id` as text in its physical unit (round-trips through
 * params_text_load exactly). Returns the length written (snprintf semantics). */
int params_format_value(unsigned id, int32_t stored, char *buf, size_t len);

/* Write every parameter as a loadable file (with units and ranges as comments). Returns 0 or −1
 * with a message in err. */
int params_file_save(const char *path, const params_t *p, char *err, size_t errlen);

#endif /* SCARA_PARAMS_FILE_H */
