/* Shared helpers of the meshlift commands (see cli_common.h). */
#include "cli_common.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void cli_set_error(char *err, size_t errlen, const char *fmt, ...)
{
    va_list ap;
    if (!err || errlen == 0)
        return;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

void cli_print_error(const char *command, const char *message)
{
    if (command)
        fprintf(stderr, "meshlift %s: %s\n", command, message);
    else
        fprintf(stderr, "meshlift: %s\n", message);
}

int cli_usage_error(const char *command, const char *fmt, ...)
{
    char message[CLI_ERR_SIZE];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    cli_print_error(command, message);
    if (command)
        fprintf(stderr, "Run 'meshlift %s --help' for usage.\n", command);
    else
        fprintf(stderr, "Run 'meshlift --help' for usage.\n");
    return CLI_EXIT_USAGE;
}

static const cli_option *find_long(const cli_option *options, size_t count,
                                   const char *name, size_t name_length)
{
    size_t i;
    for (i = 0; i < count; i++)
        if (strlen(options[i].name) == name_length &&
            strncmp(options[i].name, name, name_length) == 0)
            return &options[i];
    return NULL;
}

static const cli_option *find_short(const cli_option *options, size_t count, char c)
{
    size_t i;
    for (i = 0; i < count; i++)
        if (options[i].short_name != 0 && options[i].short_name == c)
            return &options[i];
    return NULL;
}

int cli_parse_args(const char *command, int argc, char **argv,
                   const cli_option *options, size_t option_count,
                   const char **positional, size_t max_positional, size_t *positional_count)
{
    int i;
    int options_ended = 0;

    *positional_count = 0;
    /* Help wins over every other problem on the line, so "--help" always works. */
    for (i = 0; i < argc; i++) {
        if (strcmp(argv[i], "--") == 0)
            break;
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0)
            return CLI_ARGS_HELP;
    }

    for (i = 0; i < argc; i++) {
        const char *arg = argv[i];
        const cli_option *opt;
        const char *inline_value = NULL;

        if (options_ended || arg[0] != '-' || arg[1] == '\0') {
            if (*positional_count >= max_positional) {
                cli_usage_error(command, "unexpected argument '%s'", arg);
                return CLI_ARGS_BAD;
            }
            positional[(*positional_count)++] = arg;
            continue;
        }
        if (strcmp(arg, "--") == 0) {
            options_ended = 1;
            continue;
        }
        if (arg[1] == '-') {
            const char *name = arg + 2;
            const char *eq = strchr(name, '=');
            size_t name_length = eq ? (size_t)(eq - name) : strlen(name);
            opt = find_long(options, option_count, name, name_length);
            if (eq)
                inline_value = eq + 1;
        } else {
            opt = find_short(options, option_count, arg[1]);
            if (arg[2] != '\0')
                inline_value = arg + 2;
        }
        if (!opt) {
            cli_usage_error(command, "unknown option '%s'", arg);
            return CLI_ARGS_BAD;
        }
        if (opt->value) {
            if (inline_value) {
                *opt->value = inline_value;
            } else if (i + 1 < argc) {
                *opt->value = argv[++i];
            } else {
                cli_usage_error(command, "option --%s needs a value", opt->name);
                return CLI_ARGS_BAD;
            }
        } else {
            if (inline_value) {
                cli_usage_error(command, "option --%s takes no value", opt->name);
                return CLI_ARGS_BAD;
            }
            *opt->flag = 1;
        }
    }
    return CLI_ARGS_OK;
}

static int all_digits(const char *text)
{
    if (*text == '\0')
        return 0;
    for (; *text; text++)
        if (*text < '0' || *text > '9')
            return 0;
    return 1;
}

int cli_parse_uint32(const char *text, uint32_t min, uint32_t max, uint32_t *out)
{
    unsigned long long value;
    char *end;
    if (!all_digits(text))
        return -1;
    errno = 0;
    value = strtoull(text, &end, 10);
    if (errno != 0 || *end != '\0' || value < min || value > max)
        return -1;
    *out = (uint32_t)value;
    return 0;
}

int cli_parse_double(const char *text, double *out)
{
    char *end;
    double value;
    /* strtod would skip leading white space; a flag value never has any. */
    if (*text == '\0' || *text == ' ' || *text == '\t' || *text == '\n')
        return -1;
    errno = 0;
    value = strtod(text, &end);
    if (errno == ERANGE || *end != '\0' || !isfinite(value))
        return -1;
    *out = value;
    return 0;
}

static uint64_t gcd_u64(uint64_t a, uint64_t b)
{
    while (b != 0) {
        uint64_t t = a % b;
        a = b;
        b = t;
    }
    return a;
}

/* Parses up to max_digits decimal digits; returns the count consumed, 0 on none. */
static size_t parse_digits(const char *text, size_t max_digits, uint64_t *value)
{
    size_t n = 0;
    *value = 0;
    while (text[n] >= '0' && text[n] <= '9') {
        if (n == max_digits)
            return 0;
        *value = *value * 10 + (uint64_t)(text[n] - '0');
        n++;
    }
    return n;
}

int cli_parse_fps(const char *text, uint32_t *num, uint32_t *den)
{
    uint64_t n = 0, d = 1, g;
    size_t used = parse_digits(text, 12, &n);
    const char *p = text + used;

    if (used == 0)
        return -1;
    if (*p == '/') {
        size_t dused = parse_digits(p + 1, 12, &d);
        if (dused == 0 || p[1 + dused] != '\0')
            return -1;
    } else if (*p == '.') {
        /* Exact decimal: every fraction digit multiplies the denominator by 10, so
         * 29.97 is 2997/100 and not an approximation of the binary double. */
        uint64_t fraction = 0;
        size_t fused = parse_digits(p + 1, 9, &fraction);
        size_t k;
        if (fused == 0 || p[1 + fused] != '\0')
            return -1;
        for (k = 0; k < fused; k++) {
            if (n > (UINT64_MAX - 1000000000u) / 10) /* room for the fraction */
                return -1;
            d *= 10;
            n *= 10;
        }
        n += fraction;
    } else if (*p != '\0') {
        return -1;
    }
    if (n == 0 || d == 0)
        return -1;
    g = gcd_u64(n, d);
    n /= g;
    d /= g;
    if (n > UINT32_MAX || d > UINT32_MAX)
        return -1;
    *num = (uint32_t)n;
    *den = (uint32_t)d;
    return 0;
}

static int ascii_lower(int c)
{
    return (c >= 'A' && c <= 'Z') ? c - 'A' + 'a' : c;
}

int cli_has_extension(const char *path, const char *ext)
{
    size_t plen = strlen(path), elen = strlen(ext), i;
    if (plen < elen)
        return 0;
    for (i = 0; i < elen; i++)
        if (ascii_lower((unsigned char)path[plen - elen + i]) != ascii_lower((unsigned char)ext[i]))
            return 0;
    return 1;
}

const char *cli_display_name(const char *path)
{
    return strcmp(path, "-") == 0 ? "<stdin>" : path;
}

char *cli_copy_string(const char *s)
{
    char *c = malloc(strlen(s) + 1);
    if (c)
        strcpy(c, s);
    return c;
}
