/* Temporary-then-rename outputs (see staged_output.h). */
#include "staged_output.h"

#include "cli_common.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

/* The directory part of a path ("." when there is none) and its last component,
 * ignoring trailing slashes. Returns -1 for names that cannot be created. */
static int split_path(const char *path, char **dir, char **base)
{
    size_t len = strlen(path);
    const char *slash;
    char *trimmed;

    *dir = *base = NULL;
    while (len > 1 && path[len - 1] == '/')
        len--;
    trimmed = malloc(len + 1);
    if (!trimmed)
        return -1;
    memcpy(trimmed, path, len);
    trimmed[len] = '\0';
    slash = strrchr(trimmed, '/');
    *base = cli_copy_string(slash ? slash + 1 : trimmed);
    if (!slash)
        *dir = cli_copy_string(".");
    else if (slash == trimmed)
        *dir = cli_copy_string("/");
    else {
        *dir = malloc((size_t)(slash - trimmed) + 1);
        if (*dir) {
            memcpy(*dir, trimmed, (size_t)(slash - trimmed));
            (*dir)[slash - trimmed] = '\0';
        }
    }
    free(trimmed);
    if (!*dir || !*base || **base == '\0' || strcmp(*base, ".") == 0 || strcmp(*base, "..") == 0) {
        free(*dir);
        free(*base);
        *dir = *base = NULL;
        return -1;
    }
    return 0;
}

static char *join3(const char *a, const char *b, const char *c)
{
    char *s = malloc(strlen(a) + strlen(b) + strlen(c) + 1);
    if (s) {
        strcpy(s, a);
        strcat(s, b);
        strcat(s, c);
    }
    return s;
}

/* An existing folder may be replaced only if it looks like frames we would write. */
static int check_replaceable_folder(const char *path, char *err, size_t errlen)
{
    DIR *dir = opendir(path);
    struct dirent *entry;
    int status = 0;
    if (!dir) {
        cli_set_error(err, errlen, "%s: cannot read the existing folder: %s", path, strerror(errno));
        return -1;
    }
    while ((entry = readdir(dir)) != NULL) {
        const char *name = entry->d_name;
        struct stat st;
        char *full;
        int regular;
        if (strcmp(name, ".") == 0 || strcmp(name, "..") == 0)
            continue;
        full = join3(path, "/", name);
        regular = full && lstat(full, &st) == 0 && S_ISREG(st.st_mode);
        free(full);
        if (!regular || !cli_has_extension(name, ".obj")) {
            cli_set_error(err, errlen, "%s: will not replace this folder, even with --force: "
                          "it contains '%.200s', which is not an OBJ frame", path, name);
            status = -1;
            break;
        }
    }
    closedir(dir);
    return status;
}

/* Deletes the files of a folder we created (or checked), then the folder. */
static void remove_folder(const char *path)
{
    DIR *dir = opendir(path);
    struct dirent *entry;
    if (dir) {
        while ((entry = readdir(dir)) != NULL) {
            char *full;
            if (strcmp(entry->d_name, ".") == 0 || strcmp(entry->d_name, "..") == 0)
                continue;
            full = join3(path, "/", entry->d_name);
            if (full)
                unlink(full);
            free(full);
        }
        closedir(dir);
    }
    rmdir(path);
}

static void remove_output(const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0)
        return;
    if (S_ISDIR(st.st_mode))
        remove_folder(path);
    else
        unlink(path);
}

static mode_t current_umask(void)
{
    mode_t mask = umask(0);
    umask(mask);
    return mask;
}

/* Whether a file starts like something meshlift writes: the stream signature or a
 * PC2 point cache header. */
static int is_meshlift_output(const char *path)
{
    static const unsigned char mlf[8] = { 0x8A, 'M', 'L', 'F', 0x0D, 0x0A, 0x1A, 0x0A };
    unsigned char head[12];
    size_t got;
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    got = fread(head, 1, sizeof head, f);
    fclose(f);
    return (got >= 8 && memcmp(head, mlf, 8) == 0) || (got == 12 && memcmp(head, "POINTCACHE2", 12) == 0);
}

int staged_output_begin(staged_output *out, const char *final_path, int is_folder,
                        int force, char *err, size_t errlen)
{
    struct stat st;
    char *dir, *base;

    memset(out, 0, sizeof *out);
    out->is_folder = is_folder;
    out->force = force;

    if (split_path(final_path, &dir, &base) != 0) {
        cli_set_error(err, errlen, "'%s' is not a usable output name", final_path);
        return -1;
    }
    out->final_path = join3(dir, "/", base);
    out->temp_path = join3(dir, "/.", base);
    if (out->temp_path) {
        char *t = join3(out->temp_path, ".tmp-", "XXXXXX");
        free(out->temp_path);
        out->temp_path = t;
    }
    free(dir);
    free(base);
    if (!out->final_path || !out->temp_path) {
        cli_set_error(err, errlen, "%s: out of memory", final_path);
        goto failed;
    }

    if (lstat(final_path, &st) == 0) {
        if (!force && S_ISREG(st.st_mode) && is_meshlift_output(final_path)) {
            /* an earlier output of ours (a meshlift stream or a point cache), as when a
             * script reruns: replacing it loses nothing the user gave, and is said */
            fprintf(stderr, "meshlift: replacing %s\n", final_path);
            out->force = 1;
        } else if (!force) {
            cli_set_error(err, errlen, "%s already exists and is not a meshlift stream or point cache "
                          "(use --force to replace it)", final_path);
            goto failed;
        }
        if (S_ISDIR(st.st_mode) && check_replaceable_folder(final_path, err, errlen) != 0)
            goto failed;
    } else if (errno != ENOENT) {
        cli_set_error(err, errlen, "%s: %s", final_path, strerror(errno));
        goto failed;
    }

    if (is_folder) {
        if (!mkdtemp(out->temp_path)) {
            cli_set_error(err, errlen, "%s: cannot create a temporary folder next to it: %s",
                          final_path, strerror(errno));
            goto failed;
        }
    } else {
        int fd = mkstemp(out->temp_path);
        if (fd < 0) {
            cli_set_error(err, errlen, "%s: cannot create a temporary file next to it: %s",
                          final_path, strerror(errno));
            goto failed;
        }
        close(fd);
    }
    return 0;

failed:
    free(out->final_path);
    free(out->temp_path);
    out->final_path = out->temp_path = NULL;
    return -1;
}

/* Replaces an existing output: move it aside, move ours in, then delete the old
 * one, so a failure in the middle never leaves the user with neither. */
static int replace_existing(staged_output *out, char *err, size_t errlen)
{
    char *aside = join3(out->temp_path, ".old", "");
    if (!aside) {
        cli_set_error(err, errlen, "%s: out of memory", out->final_path);
        return -1;
    }
    if (rename(out->final_path, aside) != 0) {
        cli_set_error(err, errlen, "%s: cannot move the old output aside: %s", out->final_path,
                      strerror(errno));
        free(aside);
        return -1;
    }
    if (rename(out->temp_path, out->final_path) != 0) {
        int saved = errno;
        rename(aside, out->final_path);
        cli_set_error(err, errlen, "%s: cannot rename the new output into place: %s",
                      out->final_path, strerror(saved));
        free(aside);
        return -1;
    }
    remove_output(aside);
    free(aside);
    return 0;
}

int staged_output_commit(staged_output *out, char *err, size_t errlen)
{
    struct stat st;
    int status = 0;

    /* mkstemp/mkdtemp create private modes; give the result the usual ones. */
    chmod(out->temp_path, (out->is_folder ? 0777 : 0666) & ~current_umask());

    if (lstat(out->final_path, &st) == 0) {
        if (!out->force) {
            cli_set_error(err, errlen, "%s already exists (use --force to replace it)",
                          out->final_path);
            status = -1;
        } else if (!out->is_folder && !S_ISDIR(st.st_mode)) {
            /* File over file: rename replaces atomically. */
            if (rename(out->temp_path, out->final_path) != 0) {
                cli_set_error(err, errlen, "%s: cannot rename the new output into place: %s",
                              out->final_path, strerror(errno));
                status = -1;
            }
        } else if (S_ISDIR(st.st_mode) &&
                   check_replaceable_folder(out->final_path, err, errlen) != 0) {
            status = -1;
        } else {
            status = replace_existing(out, err, errlen);
        }
    } else if (!out->is_folder) {
        /* link() fails if the name appeared meanwhile, so even a race cannot make us
         * overwrite something; fall back to rename where hard links do not exist. */
        if (link(out->temp_path, out->final_path) == 0) {
            unlink(out->temp_path);
        } else if (errno == EEXIST) {
            cli_set_error(err, errlen, "%s already exists (use --force to replace it)",
                          out->final_path);
            status = -1;
        } else if (rename(out->temp_path, out->final_path) != 0) {
            cli_set_error(err, errlen, "%s: cannot rename the new output into place: %s",
                          out->final_path, strerror(errno));
            status = -1;
        }
    } else if (rename(out->temp_path, out->final_path) != 0) {
        cli_set_error(err, errlen, "%s: cannot rename the new output into place: %s",
                      out->final_path, strerror(errno));
        status = -1;
    }

    if (status != 0) {
        staged_output_abort(out);
        return -1;
    }
    free(out->final_path);
    free(out->temp_path);
    out->final_path = out->temp_path = NULL;
    return 0;
}

void staged_output_abort(staged_output *out)
{
    if (out->temp_path) {
        if (out->is_folder)
            remove_folder(out->temp_path);
        else
            unlink(out->temp_path);
    }
    free(out->final_path);
    free(out->temp_path);
    out->final_path = out->temp_path = NULL;
}
