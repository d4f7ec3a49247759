/* The frames of an animation stored as a folder of OBJ files, in frame order.
 *
 * Order is "natural": runs of digits compare as numbers, so frame_2.obj comes
 * before frame_10.obj and 0001.obj ... 0048.obj sort as expected whatever the
 * padding. Only regular files whose names end in .obj (any case) count; hidden
 * files (leading '.') and everything else in the folder are ignored. */
#ifndef FRAME_FOLDER_H
#define FRAME_FOLDER_H

#include <stddef.h>

typedef struct frame_folder {
    char *folder;
    char **names;     /* sorted file names, without the folder */
    size_t count;
    char *path;       /* scratch for frame_folder_path */
    size_t path_capacity;
} frame_folder;

/* Lists the folder. Returns 0 (count may be 0), or -1 with a message. */
int frame_folder_open(const char *folder, frame_folder *out, char *err, size_t errlen);

/* The same listing and order for the files whose names end in extension (".pc2"). */
int frame_folder_list(const char *folder, const char *extension, frame_folder *out, char *err, size_t errlen);

/* "folder/name" of frame i; valid until the next call or close. */
const char *frame_folder_path(frame_folder *ff, size_t i);

void frame_folder_close(frame_folder *ff);

/* The order used: negative, zero or positive like strcmp. Ties between names that
 * are numerically equal ("1.obj", "01.obj") fall back to strcmp, so the order is
 * total and deterministic. */
int frame_name_compare(const char *a, const char *b);

#endif
