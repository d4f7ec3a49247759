/* Listing of OBJ frame folders (see frame_folder.h). */
#include "frame_folder.h"

#include "cli_common.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* A folder with more files than this is not an animation we can encode anyway
 * (the frame count is 32-bit) and listing it would only waste memory. */
#define MAX_FRAMES ((size_t)1 << 26)

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

int frame_name_compare(const char *a, const char *b)
{
    const char *pa = a, *pb = b;
    while (*pa && *pb) {
        if (is_digit(*pa) && is_digit(*pb)) {
            const char *ea, *eb;
            size_t la, lb;
            int c;
            /* Compare the digit runs as numbers of any length: drop leading zeros,
             * then the longer run is larger, else compare digit by digit. */
            while (*pa == '0' && is_digit(pa[1]))
                pa++;
            while (*pb == '0' && is_digit(pb[1]))
                pb++;
            for (ea = pa; is_digit(*ea); ea++) {}
            for (eb = pb; is_digit(*eb); eb++) {}
            la = (size_t)(ea - pa);
            lb = (size_t)(eb - pb);
            if (la != lb)
                return la < lb ? -1 : 1;
            c = memcmp(pa, pb, la);
            if (c != 0)
                return c < 0 ? -1 : 1;
            pa = ea;
            pb = eb;
        } else {
            if (*pa != *pb)
                return (unsigned char)*pa < (unsigned char)*pb ? -1 : 1;
            pa++;
            pb++;
        }
    }
    if (*pa || *pb)
        return *pa ? 1 : -1;
    return strcmp(a, b);
}

static int compare_names(const void *a, const void *b)
{
    return frame_name_compare(*(char *const *)a, *(char *const *)b);
}

static int ensure_path_capacity(frame_folder *ff, size_t needed)
{
    char *bigger;
    if (needed <= ff->path_capacity)
        return 0;
    bigger = realloc(ff->path, needed);
    if (!bigger)
        return -1;
    ff->path = bigger;
    ff->path_capacity = needed;
    return 0;
}

int frame_folder_open(const char *folder, frame_folder *out, char *err, size_t errlen)
{
    return frame_folder_list(folder, ".obj", out, err, errlen);
}

int frame_folder_list(const char *folder, const char *extension, frame_folder *out, char *err, size_t errlen)
{
    DIR *dir;
    struct dirent *entry;
    size_t capacity = 0;

    memset(out, 0, sizeof *out);
    out->folder = cli_copy_string(folder);
    if (!out->folder) {
        cli_set_error(err, errlen, "%s: out of memory", folder);
        return -1;
    }
    {
        /* "frames/" and "frames" name the same folder; keep messages tidy. */
        size_t len = strlen(out->folder);
        while (len > 1 && out->folder[len - 1] == '/')
            out->folder[--len] = '\0';
    }
    dir = opendir(folder);
    if (!dir) {
        cli_set_error(err, errlen, "%s: cannot open the folder: %s", folder, strerror(errno));
        frame_folder_close(out);
        return -1;
    }
    while ((entry = readdir(dir)) != NULL) {
        const char *name = entry->d_name;
        struct stat st;
        char *copy;
        if (name[0] == '.' || !cli_has_extension(name, extension))
            continue;
        if (ensure_path_capacity(out, strlen(out->folder) + strlen(name) + 2) != 0)
            goto out_of_memory;
        sprintf(out->path, "%s/%s", out->folder, name);
        if (stat(out->path, &st) != 0 || !S_ISREG(st.st_mode))
            continue;
        if (out->count == MAX_FRAMES) {
            cli_set_error(err, errlen, "%s: more than %lu %s files", folder,
                          (unsigned long)MAX_FRAMES, extension);
            closedir(dir);
            frame_folder_close(out);
            return -1;
        }
        if (out->count == capacity) {
            size_t grown = capacity ? 2 * capacity : 64;
            char **bigger = realloc(out->names, grown * sizeof *bigger);
            if (!bigger)
                goto out_of_memory;
            out->names = bigger;
            capacity = grown;
        }
        copy = cli_copy_string(name);
        if (!copy)
            goto out_of_memory;
        out->names[out->count++] = copy;
    }
    closedir(dir);
    if (out->count > 1)
        qsort(out->names, out->count, sizeof *out->names, compare_names);
    return 0;

out_of_memory:
    closedir(dir);
    frame_folder_close(out);
    cli_set_error(err, errlen, "%s: out of memory", folder);
    return -1;
}

const char *frame_folder_path(frame_folder *ff, size_t i)
{
    const char *name = ff->names[i];
    if (ensure_path_capacity(ff, strlen(ff->folder) + strlen(name) + 2) != 0)
        return NULL;
    sprintf(ff->path, "%s/%s", ff->folder, name);
    return ff->path;
}

void frame_folder_close(frame_folder *ff)
{
    size_t i;
    for (i = 0; i < ff->count; i++)
        free(ff->names[i]);
    free(ff->names);
    free(ff->folder);
    free(ff->path);
    memset(ff, 0, sizeof *ff);
}
