/* Helpers shared by the meshlift commands: exit codes, error messages, option
 * parsing and strict number parsing. Nothing here touches files. */
#ifndef CLI_COMMON_H
#define CLI_COMMON_H

#include <stddef.h>
#include <stdint.h>

/* CLI_EXIT_DAMAGED: decode --resilient wrote its output, but frames were lost to
 * damaged input (and replaced by their nearest decoded frames). */
enum { CLI_EXIT_OK = 0, CLI_EXIT_ERROR = 1, CLI_EXIT_USAGE = 2, CLI_EXIT_DAMAGED = 3 };

/* Size of the error buffers the I/O modules fill. Long enough for two paths. */
#define CLI_ERR_SIZE 2048

/* Upper bounds on what the readers accept, so a hostile or broken file cannot make
 * us allocate without limit. The decoder is configured with the same limits, so
 * whatever the CLI can encode it can also decode. */
#define CLI_MAX_VERTICES (1u << 24)
#define CLI_MAX_TRIANGLES (1u << 25)

#if defined(__GNUC__)
#define CLI_PRINTF(fmt, first) __attribute__((format(printf, fmt, first)))
#else
#define CLI_PRINTF(fmt, first)
#endif

/* snprintf into an error buffer; a NULL or empty buffer is allowed. */
void cli_set_error(char *err, size_t errlen, const char *fmt, ...) CLI_PRINTF(3, 4);

/* Prints "meshlift COMMAND: message" on stderr. */
void cli_print_error(const char *command, const char *message);

/* Prints a usage error with a pointer to --help and returns CLI_EXIT_USAGE. */
int cli_usage_error(const char *command, const char *fmt, ...) CLI_PRINTF(2, 3);

/* One option of a command. Options with a value store a pointer into argv in
 * *value (the last occurrence wins); flags set *flag to 1. */
typedef struct cli_option {
    const char *name;   /* long name without the leading "--" */
    char short_name;    /* e.g. 'o' for -o, or 0 */
    const char **value; /* non-NULL: the option takes a value */
    int *flag;          /* used when value is NULL */
} cli_option;

enum { CLI_ARGS_OK = 0, CLI_ARGS_HELP = 1, CLI_ARGS_BAD = 2 };

/* Parses argv[0..argc) (the words after the command name). Accepts "--name value",
 * "--name=value", "-o value", "-ovalue", and "--" to end the options; "-" alone is
 * a positional argument (standard input). Returns CLI_ARGS_HELP if -h/--help occurs
 * anywhere before "--", CLI_ARGS_BAD after printing a usage error. */
int cli_parse_args(const char *command, int argc, char **argv,
                   const cli_option *options, size_t option_count,
                   const char **positional, size_t max_positional, size_t *positional_count);

/* Strict parsers: the whole text must be the number (no sign for unsigned, no
 * surrounding spaces). Return 0 on success, -1 otherwise. */
int cli_parse_uint32(const char *text, uint32_t min, uint32_t max, uint32_t *out);
int cli_parse_double(const char *text, double *out); /* finite values only */

/* Parses a frame rate: "30", "29.97" (-> 2997/100), or "30000/1001"; the fraction
 * is reduced and must be positive and fit in 32 bits. Returns 0 or -1. */
int cli_parse_fps(const char *text, uint32_t *num, uint32_t *den);

/* A copy of s in memory of its own (free it), or NULL when out of memory. */
char *cli_copy_string(const char *s);

/* Nonzero when path ends in ext (e.g. ".pc2"), compared without regard to ASCII case. */
int cli_has_extension(const char *path, const char *ext);

/* The name to show for a path in messages ("-" is standard input). */
const char *cli_display_name(const char *path);

#endif
