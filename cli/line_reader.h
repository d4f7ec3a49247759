/* Reads a text file line by line through one reusable buffer, so parsing a large
 * OBJ does not allocate per line. Lines are bounded (LINE_READER_MAX_LINE) so a
 * file without newlines cannot make the buffer grow without limit. */
#ifndef LINE_READER_H
#define LINE_READER_H

#include <stddef.h>
#include <stdio.h>

#define LINE_READER_MAX_LINE ((size_t)1 << 24)

typedef struct line_reader {
    FILE *file;
    char *buffer;
    size_t capacity;
    size_t start, end;          /* unread bytes are buffer[start..end) */
    int at_eof;
    unsigned long line_number;  /* of the line last returned, 1-based */
} line_reader;

enum { LINE_OK = 1, LINE_END = 0, LINE_READ_ERROR = -1, LINE_TOO_LONG = -2, LINE_NO_MEMORY = -3 };

/* Returns 0, or LINE_NO_MEMORY. */
int line_reader_init(line_reader *reader, FILE *file);

/* Gives the next line, NUL-terminated, without its "\n" or "\r\n"; *line stays
 * valid until the next call. Returns LINE_OK, LINE_END, or an error code. */
int line_reader_next(line_reader *reader, char **line, size_t *length);

void line_reader_free(line_reader *reader);

#endif
