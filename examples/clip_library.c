/* A game's clip library: two characters, each with walk, run and idle clips, each
 * clip a stream of its own over its character's mesh. The engine decodes each
 * mesh's connectivity once (ml_mesh_create, from any clip of it that holds it) and
 * gives it to the decoder of every clip of that character (ml_decoder_config.mesh):
 * no clip pays the connectivity's decoding (the stream setup) or holds its memory
 * again. The clips after the first of a character are encoded with
 * ml_encoder_config.mesh, so they do not even carry the connectivity (CONN method
 * 2: its name, 13 bytes); the engine finds each clip's mesh by that name
 * (ml_decoder_get_conn_name against ml_mesh_get_name), whatever order the clips
 * come in. Each clip's frames are checked against the same clip encoded alone and
 * decoded on its own. Built and run by `make check`. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include "meshlift.h"

typedef struct { unsigned char *data; size_t size; } bytes;

static int on_bytes(void *user, const void *data, size_t size)
{
    bytes *b = user;
    unsigned char *p = realloc(b->data, b->size + size);
    if (!p) return 1;
    memcpy(p + b->size, data, size);
    b->data = p;
    b->size += size;
    return 0;
}

enum { CHARACTERS = 2, CLIPS = 3, MAX_V = 256, MAX_FRAMES = 64 };

/* A character: a sheet of gx by gy vertices (its triangles in tris). */
typedef struct character {
    const char *name;
    uint32_t gx, gy, nt;
    uint32_t tris[2 * 15 * 15 * 3];
} character;

static void make_character(character *ch, const char *name, uint32_t gx, uint32_t gy)
{
    uint32_t x, y;
    ch->name = name;
    ch->gx = gx;
    ch->gy = gy;
    ch->nt = 0;
    for (y = 0; y + 1 < gy; y++)
        for (x = 0; x + 1 < gx; x++) {
            const uint32_t a = y * gx + x;
            uint32_t *t = ch->tris + 3 * ch->nt;
            t[0] = a; t[1] = a + 1; t[2] = a + gx;
            t[3] = a + 1; t[4] = a + gx + 1; t[5] = a + gx;
            ch->nt += 2;
        }
}

/* One clip: a wave of its own speed and amplitude over the sheet; named by mesh
 * (may be NULL: the clip holds its connectivity). */
static int encode_clip(const character *ch, uint32_t frames, double speed, double amp, const ml_mesh *mesh,
                       bytes *out)
{
    static float xyz[MAX_V * 3];
    const uint32_t V = ch->gx * ch->gy;
    ml_encoder_config ec;
    ml_encoder *enc;
    uint32_t t, v;
    out->data = NULL;
    out->size = 0;
    ml_encoder_config_default(&ec);
    ec.frame_count = frames;
    ec.quality = 60;
    ec.write = on_bytes;
    ec.write_user = out;
    ec.mesh = mesh;
    if (ml_encoder_create(&ec, V, ch->tris, ch->nt, &enc) != ML_OK) return 0;
    for (t = 0; t < frames; t++) {
        for (v = 0; v < V; v++) {
            xyz[3 * v + 0] = (float)(v % ch->gx) / ch->gx;
            xyz[3 * v + 1] = (float)(v / ch->gx) / ch->gy;
            xyz[3 * v + 2] = (float)(amp * sin(speed * t + 0.4 * (v % ch->gx)) * cos(0.3 * (v / ch->gx)));
        }
        if (ml_encoder_push_frame(enc, xyz) != ML_OK) return 0;
    }
    if (ml_encoder_finish(enc) != ML_OK) return 0;
    ml_encoder_destroy(enc);
    return 1;
}

/* The name of the connectivity a clip holds or names: a decoder without a mesh
 * reads up to its CONN chunk (and stops there for a named clip). */
static int clip_name(const bytes *clip, ml_conn_name *name)
{
    ml_decoder_config dc;
    ml_decoder *dec;
    size_t pos = 0;
    int found = 0;
    ml_decoder_config_default(&dc);
    if (ml_decoder_create(&dc, &dec) != ML_OK) return 0;
    while (pos < clip->size && !found) {
        size_t used = 0, piece = clip->size - pos < 64 ? clip->size - pos : 64;
        const ml_status s = ml_decoder_push(dec, clip->data + pos, piece, &used);
        pos += used;
        found = ml_decoder_get_conn_name(dec, name) == ML_OK;
        if (s != ML_OK || used == 0) break;
    }
    ml_decoder_destroy(dec);
    return found;
}

/* The engine's lookup: the loaded mesh that goes by the clip's name, or NULL. */
static const ml_mesh *find_mesh(ml_mesh *const *meshes, int count, const ml_conn_name *want)
{
    int i;
    for (i = 0; i < count; i++) {
        ml_conn_name have;
        if (ml_mesh_get_name(meshes[i], &have) == ML_OK && have.payload_bytes == want->payload_bytes &&
            have.hash == want->hash)
            return meshes[i];
    }
    return NULL;
}

/* Decodes a whole clip into frames (frames * V * 3 floats); returns the frame
 * count, or 0 on error; *peak the decoder's peak memory, *used whether it took
 * the mesh. */
static uint32_t decode_clip(const bytes *clip, const ml_mesh *mesh, uint32_t V, float *frames, uint64_t *peak,
                            int *used_mesh)
{
    ml_decoder_config dc;
    ml_decoder *dec;
    size_t pos = 0;
    uint32_t n = 0, index;
    ml_decoder_config_default(&dc);
    dc.mesh = mesh;
    if (ml_decoder_create(&dc, &dec) != ML_OK) return 0;
    while (pos < clip->size) {
        size_t used;
        if (ml_decoder_push(dec, clip->data + pos, clip->size - pos, &used) != ML_OK) { n = 0; break; }
        pos += used;
        while (n < MAX_FRAMES && ml_decoder_pull_frame(dec, frames + (size_t)n * V * 3, &index) == ML_OK) n++;
    }
    if (ml_decoder_finish(dec) != ML_OK) n = 0;
    *peak = ml_decoder_peak_memory(dec);
    *used_mesh = ml_decoder_uses_mesh(dec);
    ml_decoder_destroy(dec);
    return n;
}

int main(void)
{
    static const char *clip_names[CLIPS] = { "walk", "run", "idle" };
    static const uint32_t length[CLIPS] = { 48, 32, 64 };
    static const double speed[CLIPS] = { 0.13, 0.26, 0.05 }, amp[CLIPS] = { 0.08, 0.12, 0.02 };
    static float shared[MAX_FRAMES * MAX_V * 3], own[MAX_FRAMES * MAX_V * 3];
    static character ch[CHARACTERS];
    bytes clip[CHARACTERS][CLIPS], alone[CHARACTERS][CLIPS];
    ml_mesh *meshes[CHARACTERS] = { NULL, NULL };
    int h, c, i, ok = 1;

    make_character(&ch[0], "fox", 16, 12);
    make_character(&ch[1], "owl", 12, 16);   /* as many vertices and triangles, other faces */
    for (h = 0; h < CHARACTERS; h++) {
        /* the first clip holds the connectivity; the mesh is made from it (at
         * authoring time here; an engine makes it at load time) and the other clips
         * only name it */
        for (c = 0; c < CLIPS; c++) {
            const double sp = speed[c] * (1 + h), am = amp[c] / (1 + h);
            if (!encode_clip(&ch[h], length[c], sp, am, c ? meshes[h] : NULL, &clip[h][c]) ||
                !encode_clip(&ch[h], length[c], sp, am, NULL, &alone[h][c]))
                return 1;
            if (c == 0 && ml_mesh_create(clip[h][0].data, clip[h][0].size, NULL, &meshes[h]) != ML_OK) return 1;
        }
    }
    for (h = 0; h < CHARACTERS; h++)
        printf("%s mesh: %llu bytes, shared by %d clips\n", ch[h].name,
               (unsigned long long)ml_mesh_memory(meshes[h]), CLIPS);

    /* load time: the clips in any order, each given the mesh that goes by its name */
    for (i = 0; i < CHARACTERS * CLIPS; i++) {
        const int hh = (i * 5 + 1) % (CHARACTERS * CLIPS) / CLIPS, cc = (i * 5 + 1) % CLIPS;
        const uint32_t V = ch[hh].gx * ch[hh].gy;
        const bytes *b = &clip[hh][cc];
        ml_conn_name name;
        const ml_mesh *mesh;
        uint64_t peak_shared, peak_own;
        int took, took_own, same;
        uint32_t n, n_own;
        if (!clip_name(b, &name)) { printf("%s %s: no connectivity name\n", ch[hh].name, clip_names[cc]); return 1; }
        mesh = find_mesh(meshes, CHARACTERS, &name);
        n = decode_clip(b, mesh, V, shared, &peak_shared, &took);
        n_own = decode_clip(&alone[hh][cc], NULL, V, own, &peak_own, &took_own);
        same = mesh == meshes[hh] && n == length[cc] && n_own == n &&
               memcmp(shared, own, (size_t)n * V * 3 * sizeof(float)) == 0;
        printf("%s %s: %u frames, %zu bytes (%zu alone, %s %016llx); decoder peak %llu bytes with the mesh, "
               "%llu decoding its own; %s\n", ch[hh].name, clip_names[cc], n, b->size, alone[hh][cc].size,
               name.external ? "names" : "holds", (unsigned long long)name.hash, (unsigned long long)peak_shared,
               (unsigned long long)peak_own, same && took && !took_own ? "same frames" : "MISMATCH");
        if (!same || !took || took_own || (cc > 0) != !!name.external) ok = 0;
    }
    for (h = 0; h < CHARACTERS; h++) {
        ml_mesh_destroy(meshes[h]);
        for (c = 0; c < CLIPS; c++) { free(clip[h][c].data); free(alone[h][c].data); }
    }
    return ok ? 0 : 1;
}
