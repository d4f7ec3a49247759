/* An output file or folder that appears under its final name only when it is
 * complete. Everything is written into a hidden temporary sibling
 * (".NAME.tmp-XXXXXX" in the same directory, so the final rename stays on one file
 * system and is atomic for files); commit renames it into place, abort removes it.
 *
 * An existing output is never replaced unless force is set. Even then, an existing
 * folder is replaced only if it holds nothing but .obj files, so a mistyped
 * "-o ~/Documents --force" cannot delete unrelated data. */
#ifndef STAGED_OUTPUT_H
#define STAGED_OUTPUT_H

#include <stddef.h>

typedef struct staged_output {
    char *final_path;
    char *temp_path;  /* write here */
    int is_folder;
    int force;
} staged_output;

/* Checks that final_path may be written and creates the temporary file (empty) or
 * folder. Returns 0, or -1 with a message (and nothing created). */
int staged_output_begin(staged_output *out, const char *final_path, int is_folder,
                        int force, char *err, size_t errlen);

/* Moves the finished temporary into place (replacing an existing output only when
 * force was given). Afterwards the staged_output is empty. Returns 0, or -1 with a
 * message, in which case the temporary has been removed and any old output kept. */
int staged_output_commit(staged_output *out, char *err, size_t errlen);

/* Removes the temporary and frees everything. Safe after commit and on an empty
 * (zeroed) staged_output. */
void staged_output_abort(staged_output *out);

#endif
