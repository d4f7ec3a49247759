/* Buffered line reading (see line_reader.h). */
#include "line_reader.h"

#include <stdlib.h>
#include <string.h>

#define INITIAL_CAPACITY ((size_t)1 << 16)

int line_reader_init(line_reader *reader, FILE *file)
{
    memset(reader, 0, sizeof *reader);
    reader->file = file;
    reader->buffer = malloc(INITIAL_CAPACITY);
    if (!reader->buffer)
        return LINE_NO_MEMORY;
    reader->capacity = INITIAL_CAPACITY;
    return 0;
}

static void finish_line(line_reader *reader, char *line, size_t length,
                        char **out_line, size_t *out_length)
{
    if (length > 0 && line[length - 1] == '\r')
        line[--length] = '\0';
    reader->line_number++;
    *out_line = line;
    *out_length = length;
}

int line_reader_next(line_reader *reader, char **line, size_t *length)
{
    for (;;) {
        char *begin = reader->buffer + reader->start;
        size_t available = reader->end - reader->start;
        char *newline = memchr(begin, '\n', available);
        size_t got;

        if (newline) {
            *newline = '\0';
            reader->start = (size_t)(newline - reader->buffer) + 1;
            finish_line(reader, begin, (size_t)(newline - begin), line, length);
            return LINE_OK;
        }
        if (reader->at_eof) {
            if (available == 0)
                return LINE_END;
            /* A last line without a newline; one byte is always kept free for this. */
            begin[available] = '\0';
            reader->start = reader->end;
            finish_line(reader, begin, available, line, length);
            return LINE_OK;
        }
        if (reader->start > 0) {
            memmove(reader->buffer, begin, available);
            reader->start = 0;
            reader->end = available;
        }
        if (reader->end + 1 >= reader->capacity) {
            size_t grown = reader->capacity * 2;
            char *bigger;
            if (reader->capacity > LINE_READER_MAX_LINE)
                return LINE_TOO_LONG;
            bigger = realloc(reader->buffer, grown);
            if (!bigger)
                return LINE_NO_MEMORY;
            reader->buffer = bigger;
            reader->capacity = grown;
        }
        got = fread(reader->buffer + reader->end, 1, reader->capacity - 1 - reader->end,
                    reader->file);
        reader->end += got;
        if (got == 0) {
            if (ferror(reader->file))
                return LINE_READ_ERROR;
            reader->at_eof = 1;
        }
    }
}

void line_reader_free(line_reader *reader)
{
    free(reader->buffer);
    reader->buffer = NULL;
    reader->capacity = 0;
}
