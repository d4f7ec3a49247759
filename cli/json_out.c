/* JSON value printing (see json_out.h). */
#include "json_out.h"

#include <math.h>
#include <string.h>

/* Length of the well-formed UTF-8 sequence at s (at most left bytes), or 0. */
static size_t utf8_sequence(const unsigned char *s, size_t left)
{
    size_t n, i;
    if (s[0] >= 0xc2 && s[0] <= 0xdf)
        n = 2;
    else if (s[0] >= 0xe0 && s[0] <= 0xef)
        n = 3;
    else if (s[0] >= 0xf0 && s[0] <= 0xf4)
        n = 4;
    else
        return 0;
    if (n > left)
        return 0;
    for (i = 1; i < n; i++)
        if ((s[i] & 0xc0) != 0x80)
            return 0;
    return n;
}

static void write_escaped(FILE *out, const char *bytes, size_t length, int allow_utf8)
{
    const unsigned char *s = (const unsigned char *)bytes;
    size_t i = 0;
    fputc('"', out);
    while (i < length) {
        unsigned char c = s[i];
        if (c == '"' || c == '\\') {
            fprintf(out, "\\%c", c);
            i++;
        } else if (c >= 0x20 && c < 0x7f) {
            fputc(c, out);
            i++;
        } else if (c < 0x20 || c == 0x7f) {
            fprintf(out, "\\u%04x", c);
            i++;
        } else {
            /* Valid UTF-8 (a file name) passes through; any other byte would make
             * the output invalid JSON, so it becomes U+FFFD. */
            size_t n = allow_utf8 ? utf8_sequence(s + i, length - i) : 0;
            if (n > 0) {
                fwrite(s + i, 1, n, out);
                i += n;
            } else {
                fputs("\\ufffd", out);
                i++;
            }
        }
    }
    fputc('"', out);
}

void json_bytes(FILE *out, const char *bytes, size_t length)
{
    write_escaped(out, bytes, length, 0);
}

void json_string(FILE *out, const char *s)
{
    write_escaped(out, s, strlen(s), 1);
}

void json_number(FILE *out, double value)
{
    if (isfinite(value))
        fprintf(out, "%.10g", value);
    else
        fputs("null", out);
}
