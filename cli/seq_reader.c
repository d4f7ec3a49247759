/* Frame-by-frame reading of animations in any supported container (see seq_reader.h). */
#include "seq_reader.h"

#include "cli_common.h"
#include "frame_folder.h"
#include "mlf_source.h"
#include "obj.h"
#include "pc2.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

typedef enum input_kind { INPUT_OBJ_FOLDER, INPUT_OBJ_FILE, INPUT_PC2, INPUT_MLF, INPUT_GLTF } input_kind;

struct seq_reader {
    input_kind kind;
    char *name;               /* the input as named in messages */
    uint32_t vertex_count;
    uint32_t frame_count;     /* 0 = unknown */
    uint32_t frames_read;
    const uint32_t *triangles;
    uint32_t triangle_count;
    uint32_t fps_num, fps_den; /* 0/0 = unknown */

    obj_mesh mesh;            /* OBJ: the first frame; PC2: the topology file's faces */
    frame_folder folder;      /* OBJ folder */
    pc2_reader *pc2;
    mlf_source *mlf;
    gltf_scene *gltf;
    frame_cache *cache;       /* OBJ folder: the frames of an earlier read, or NULL
                               * (the folder's path, folder.folder, names them) */
};

static int detect_kind(const char *path, input_kind *kind, char *err, size_t errlen)
{
    struct stat st;
    FILE *file;
    char magic[12];
    size_t got;

    if (strcmp(path, "-") == 0) {
        *kind = INPUT_MLF;
        return 0;
    }
    if (stat(path, &st) != 0) {
        cli_set_error(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    if (S_ISDIR(st.st_mode)) {
        *kind = INPUT_OBJ_FOLDER;
        return 0;
    }
    if (cli_has_extension(path, ".obj")) {
        *kind = INPUT_OBJ_FILE;
        return 0;
    }
    if (cli_has_extension(path, ".pc2")) {
        *kind = INPUT_PC2;
        return 0;
    }
    if (S_ISREG(st.st_mode) && gltf_is_gltf_path(path)) {
        *kind = INPUT_GLTF;
        return 0;
    }
    /* Any other name: a PC2 is recognised by its magic, the rest goes to the
     * decoder, which rejects what is not a meshlift stream by its signature. A pipe
     * or device is never sniffed: the bytes read would be lost to the decoder. */
    *kind = INPUT_MLF;
    if (!S_ISREG(st.st_mode))
        return 0;
    file = fopen(path, "rb");
    if (!file) {
        cli_set_error(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    got = fread(magic, 1, sizeof magic, file);
    fclose(file);
    if (got == sizeof magic && memcmp(magic, "POINTCACHE2", sizeof magic) == 0)
        *kind = INPUT_PC2;
    return 0;
}

static int open_obj_folder(seq_reader *r, const char *path, char *err, size_t errlen)
{
    const char *first;
    if (frame_folder_open(path, &r->folder, err, errlen) != 0)
        return -1;
    if (r->folder.count == 0) {
        cli_set_error(err, errlen, "%s: the folder holds no .obj files", path);
        return -1;
    }
    if (r->folder.count > UINT32_MAX) {
        cli_set_error(err, errlen, "%s: too many frames", path);
        return -1;
    }
    first = frame_folder_path(&r->folder, 0);
    if (!first) {
        cli_set_error(err, errlen, "%s: out of memory", path);
        return -1;
    }
    if (obj_read_mesh(first, &r->mesh, err, errlen) != 0)
        return -1;
    r->frame_count = (uint32_t)r->folder.count;
    return 0;
}

static int open_obj_file(seq_reader *r, const char *path, char *err, size_t errlen)
{
    if (obj_read_mesh(path, &r->mesh, err, errlen) != 0)
        return -1;
    r->frame_count = 1;
    return 0;
}

static int open_pc2(seq_reader *r, const char *path, const char *topology_path, unsigned flags,
                    char *err, size_t errlen)
{
    if (pc2_reader_open(path, &r->pc2, err, errlen) != 0)
        return -1;
    r->vertex_count = pc2_reader_point_count(r->pc2);
    r->frame_count = pc2_reader_sample_count(r->pc2);
    if (!topology_path) {
        if (flags & SEQ_READER_FACES_OPTIONAL)
            return 0;
        cli_set_error(err, errlen, "%s: a PC2 file has no faces; give the first frame as an OBJ "
                      "with --topology FRAME0.obj", path);
        return -1;
    }
    if (obj_read_mesh(topology_path, &r->mesh, err, errlen) != 0)
        return -1;
    if (r->mesh.vertex_count != r->vertex_count) {
        cli_set_error(err, errlen, "%s has %lu vertices but %s has %lu points; the topology must "
                      "be a frame of the same animation", topology_path,
                      (unsigned long)r->mesh.vertex_count, path, (unsigned long)r->vertex_count);
        return -1;
    }
    /* Only the faces are needed; positions come from the cache. */
    free(r->mesh.xyz);
    r->mesh.xyz = NULL;
    return 0;
}

static int open_gltf(seq_reader *r, const char *path, const seq_reader_options *options,
                     char *err, size_t errlen)
{
    size_t i;
    if (gltf_scene_open(path, options->gltf, &r->gltf, err, errlen) != 0)
        return -1;
    r->vertex_count = gltf_scene_vertex_count(r->gltf);
    r->frame_count = gltf_scene_frame_count(r->gltf);
    gltf_scene_fps(r->gltf, &r->fps_num, &r->fps_den);
    r->triangles = gltf_scene_triangles(r->gltf, &r->triangle_count);
    for (i = 0; options->on_ancillary && i < gltf_scene_chunk_count(r->gltf); i++) {
        char type[4];
        const void *data;
        size_t size;
        gltf_scene_chunk(r->gltf, i, type, &data, &size);
        if (options->on_ancillary(options->ancillary_user, type, data, (uint32_t)size) != 0) {
            cli_set_error(err, errlen, "%s: stopped at its %.4s chunk", path, type);
            return -1;
        }
    }
    return 0;
}

static int open_mlf(seq_reader *r, const char *path, const seq_reader_options *options,
                    char *err, size_t errlen)
{
    const ml_stream_info *info;
    if (mlf_source_open_resilient(path, options->on_ancillary, options->ancillary_user, options->resilient,
                                  &r->mlf, err, errlen) != 0)
        return -1;
    info = mlf_source_info(r->mlf);
    r->vertex_count = info->vertex_count;
    r->frame_count = info->frame_count;
    if (info->fps_num != 0 && info->fps_den != 0) {
        r->fps_num = info->fps_num;
        r->fps_den = info->fps_den;
    }
    r->triangles = mlf_source_triangles(r->mlf, &r->triangle_count);
    if (options->has_range) {
        if (r->frame_count && options->first_frame >= r->frame_count) {
            cli_set_error(err, errlen, "%s: the stream has %lu frames; frame %lu is past its end",
                          cli_display_name(path), (unsigned long)r->frame_count,
                          (unsigned long)options->first_frame);
            return -1;
        }
        if (mlf_source_set_range(r->mlf, options->first_frame, options->last_frame, err, errlen) != 0)
            return -1;
        if (r->frame_count)
            r->frame_count = (options->last_frame < r->frame_count - 1 ? options->last_frame : r->frame_count - 1)
                             - options->first_frame + 1;
    }
    return 0;
}

/* A folder that holds a point cache: the layout of a PC2 beside the OBJ of its
 * first frame (cow/cow.obj + cow/cow.pc2) is read as that PC2 with the OBJ's faces,
 * rather than as a one-frame OBJ folder that would leave the cache out unseen.
 * Sets *pc2 (and *topology when the caller gave none) to allocated paths and
 * returns 1; returns 0 for a folder with no .pc2 (an OBJ folder), -1 with a message
 * when which files belong together is not clear. */
static int resolve_point_cache_folder(const char *path, const char *topology_path, char **pc2,
                                      char **topology, char *err, size_t errlen)
{
    frame_folder caches, objs;
    int status = 0;
    *pc2 = *topology = NULL;
    if (frame_folder_list(path, ".pc2", &caches, err, errlen) != 0)
        return -1;
    if (caches.count == 0) {
        frame_folder_close(&caches);
        return 0;
    }
    if (frame_folder_list(path, ".obj", &objs, err, errlen) != 0) {
        frame_folder_close(&caches);
        return -1;
    }
    if (caches.count != 1 || (!topology_path && objs.count != 1)) {
        cli_set_error(err, errlen, "%s: the folder holds %lu .pc2 point cache%s and %lu .obj file%s: "
                      "name the point cache and its faces (FILE.pc2 --topology FRAME0.obj), or keep "
                      "only OBJ frames in the folder", caches.folder, (unsigned long)caches.count,
                      caches.count == 1 ? "" : "s", (unsigned long)objs.count, objs.count == 1 ? "" : "s");
        status = -1;
    } else {
        const char *cache_path = frame_folder_path(&caches, 0);
        const char *obj_path = topology_path ? topology_path : frame_folder_path(&objs, 0);
        *pc2 = cache_path ? cli_copy_string(cache_path) : NULL;
        *topology = obj_path ? cli_copy_string(obj_path) : NULL;
        if (!*pc2 || !*topology) {
            free(*pc2);
            free(*topology);
            *pc2 = *topology = NULL;
            cli_set_error(err, errlen, "%s: out of memory", caches.folder);
            status = -1;
        } else {
            status = 1;
        }
    }
    frame_folder_close(&caches);
    frame_folder_close(&objs);
    return status;
}

int seq_reader_open(const char *path, const char *topology_path, unsigned flags,
                    seq_reader **out, char *err, size_t errlen)
{
    return seq_reader_open_ex(path, topology_path, flags, NULL, out, err, errlen);
}

int seq_reader_open_ex(const char *path, const char *topology_path, unsigned flags,
                       const seq_reader_options *options, seq_reader **out, char *err,
                       size_t errlen)
{
    static const seq_reader_options none;
    seq_reader *r;
    input_kind kind;
    int status;

    *out = NULL;
    if (!options)
        options = &none;
    if (detect_kind(path, &kind, err, errlen) != 0)
        return -1;
    if (kind == INPUT_OBJ_FOLDER) {
        char *pc2 = NULL, *topology = NULL;
        const int found = resolve_point_cache_folder(path, topology_path, &pc2, &topology, err, errlen);
        if (found < 0)
            return -1;
        if (found > 0) {
            status = seq_reader_open_ex(pc2, topology, flags, options, out, err, errlen);
            free(pc2);
            free(topology);
            return status;
        }
    }
    if (topology_path && kind != INPUT_PC2) {
        cli_set_error(err, errlen, "%s: a topology file (--topology) is only used with .pc2 input",
                      cli_display_name(path));
        return -1;
    }
    r = calloc(1, sizeof *r);
    if (!r) {
        cli_set_error(err, errlen, "%s: out of memory", cli_display_name(path));
        return -1;
    }
    r->kind = kind;
    r->name = cli_copy_string(cli_display_name(path));
    if (!r->name) {
        free(r);
        cli_set_error(err, errlen, "%s: out of memory", cli_display_name(path));
        return -1;
    }
    switch (kind) {
    case INPUT_OBJ_FOLDER:
        status = open_obj_folder(r, path, err, errlen);
        r->cache = options->cache;
        break;
    case INPUT_OBJ_FILE:
        status = open_obj_file(r, path, err, errlen);
        break;
    case INPUT_PC2:
        status = open_pc2(r, path, topology_path, flags, err, errlen);
        break;
    case INPUT_GLTF:
        status = open_gltf(r, path, options, err, errlen);
        break;
    default:
        status = open_mlf(r, path, options, err, errlen);
        break;
    }
    if (status != 0) {
        seq_reader_close(r);
        return -1;
    }
    if (kind != INPUT_MLF && kind != INPUT_GLTF) {
        if (kind != INPUT_PC2)
            r->vertex_count = r->mesh.vertex_count;
        r->triangles = r->mesh.triangles;
        r->triangle_count = r->mesh.triangle_count;
    }
    *out = r;
    return 0;
}

uint32_t seq_reader_vertex_count(const seq_reader *reader) { return reader->vertex_count; }
uint32_t seq_reader_frame_count(const seq_reader *reader) { return reader->frame_count; }
uint32_t seq_reader_frames_read(const seq_reader *reader) { return reader->frames_read; }

uint32_t seq_reader_frames_lost(const seq_reader *reader)
{
    return reader->mlf ? mlf_source_frames_lost(reader->mlf) : 0;
}

const uint32_t *seq_reader_triangles(const seq_reader *reader, uint32_t *count)
{
    *count = reader->triangle_count;
    return reader->triangle_count ? reader->triangles : NULL;
}

int seq_reader_fps(const seq_reader *reader, uint32_t *num, uint32_t *den)
{
    if (reader->fps_num == 0 || reader->fps_den == 0)
        return 0;
    *num = reader->fps_num;
    *den = reader->fps_den;
    return 1;
}

size_t seq_reader_app_chunk_count(const seq_reader *reader)
{
    return reader->gltf ? gltf_scene_chunk_count(reader->gltf) : 0;
}

void seq_reader_app_chunk(const seq_reader *reader, size_t index, char type[4], const void **data,
                          size_t *size)
{
    gltf_scene_chunk(reader->gltf, index, type, data, size);
}

int seq_reader_is_gltf(const seq_reader *reader)
{
    return reader->kind == INPUT_GLTF;
}

int seq_reader_in_coder_order(const seq_reader *reader)
{
    ml_conn_info info;
    if (reader->kind != INPUT_MLF) return 0;
    mlf_source_connectivity(reader->mlf, &info);
    return info.traversal_order != 0;
}

uint32_t *seq_reader_coder_order(const seq_reader *reader, int triangle_list, char *err, size_t errlen)
{
    uint32_t *order;
    if (!reader->triangle_count) {
        cli_set_error(err, errlen, "it has no triangles to give the coder's vertex order");
        return NULL;
    }
    order = malloc(sizeof(uint32_t) * (size_t)reader->vertex_count);
    if (!order) {
        cli_set_error(err, errlen, "out of memory for %lu vertices", (unsigned long)reader->vertex_count);
        return NULL;
    }
    if (ml_encoder_vertex_order(reader->vertex_count, reader->triangles, reader->triangle_count, triangle_list,
                                NULL, order) != ML_OK) {
        cli_set_error(err, errlen, "the coder's vertex order could not be made");
        free(order);
        return NULL;
    }
    return order;
}

void seq_frame_to_input_order(const uint32_t *order, uint32_t vertex_count, const float *coded, float *out)
{
    uint32_t v;
    for (v = 0; v < vertex_count; v++) memcpy(out + 3 * (size_t)v, coded + 3 * (size_t)order[v], 3 * sizeof(float));
}

const char *seq_reader_frame_source(seq_reader *reader)
{
    if (reader->kind == INPUT_OBJ_FOLDER && reader->frames_read > 0) {
        const char *path = frame_folder_path(&reader->folder, reader->frames_read - 1);
        if (path)
            return path;
    }
    return reader->name;
}

const char *seq_reader_kind_name(const seq_reader *reader)
{
    switch (reader->kind) {
    case INPUT_OBJ_FOLDER: return "OBJ folder";
    case INPUT_OBJ_FILE: return "OBJ file";
    case INPUT_PC2: return "PC2 point cache";
    case INPUT_GLTF: return "glTF file";
    default: return "meshlift stream";
    }
}

int seq_reader_next(seq_reader *r, float *xyz, char *err, size_t errlen)
{
    int got;
    switch (r->kind) {
    case INPUT_OBJ_FOLDER:
    case INPUT_OBJ_FILE:
        if (r->frames_read >= r->frame_count)
            return 0;
        if (r->frames_read == 0) {
            /* The first frame was parsed at open for its topology. */
            memcpy(xyz, r->mesh.xyz, 3 * sizeof(float) * (size_t)r->vertex_count);
        } else if (!frame_cache_get(r->cache, r->folder.folder, r->vertex_count, r->frames_read, xyz)) {
            const char *path = frame_folder_path(&r->folder, r->frames_read);
            if (!path) {
                cli_set_error(err, errlen, "%s: out of memory", r->folder.folder);
                return -1;
            }
            if (obj_read_frame(path, &r->mesh, xyz, err, errlen) != 0)
                return -1;
            frame_cache_put(r->cache, r->folder.folder, r->vertex_count, r->frames_read, xyz);
        }
        got = 1;
        break;
    case INPUT_PC2:
        got = pc2_reader_next(r->pc2, xyz, err, errlen);
        break;
    case INPUT_GLTF:
        if (r->frames_read >= r->frame_count)
            return 0;
        got = gltf_scene_frame(r->gltf, r->frames_read, xyz, err, errlen) == 0 ? 1 : -1;
        break;
    default:
        got = mlf_source_next(r->mlf, xyz, err, errlen);
        break;
    }
    if (got == 1)
        r->frames_read++;
    return got;
}

void seq_reader_close(seq_reader *r)
{
    if (!r)
        return;
    obj_mesh_free(&r->mesh);
    frame_folder_close(&r->folder);
    pc2_reader_close(r->pc2);
    mlf_source_close(r->mlf);
    gltf_scene_close(r->gltf);
    free(r->name);
    free(r);
}
