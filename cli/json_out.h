/* Minimal JSON output for --json: strings escaped per RFC 8259, and numbers that
 * are always valid JSON (non-finite values become null). */
#ifndef JSON_OUT_H
#define JSON_OUT_H

#include <stdio.h>

void json_string(FILE *out, const char *s);

/* Like json_string for a fixed-size byte field that may hold any bytes. */
void json_bytes(FILE *out, const char *bytes, size_t length);

void json_number(FILE *out, double value);

#endif
