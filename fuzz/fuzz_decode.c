/* Fuzz target: decode a whole buffer pushed in one piece, pulling float frames.
 * The decoder must never crash, leak or read outside the input (an exact-size heap
 * copy), give consecutive frame indices and a final status that is ML_OK or an
 * error, and stay within its memory limit. Before an error it delivers exactly
 * the frames of the stream cut at the error's offset. Inputs whose CRCs do not match are
 * decoded a second time with them repaired, so mutations reach every parser. The
 * input's connectivity made into a mesh (ml_mesh_create, which must not leak either)
 * and given to a third decoder of the same input: the connectivity taken from it,
 * and the same frames, status and error offset. A fourth decoder is given the
 * fuzzers' known mesh (fuzz_mesh.h): a stream that names its connectivity (CONN
 * method 2; the seeds hold such clips) decodes past CONN, and any other stream
 * decodes as without it. */
#include "fuzz_common.h"
#include "fuzz_mesh.h"

static void decode_one(const uint8_t *buf, size_t size)
{
    ml_decoder_config dc;
    fuzz_alloc counter;
    fuzz_result r;
    memset(&counter, 0, sizeof(counter));
    fuzz_decoder_config(&dc, &counter);
    fuzz_decode(&dc, buf, size, NULL, 0, 1, &r);
    FUZZ_CHECK(counter.live == 0 && counter.blocks == 0);
    FUZZ_CHECK(counter.peak <= FUZZ_MAX_MEMORY);
    if (r.status == ML_OK) FUZZ_CHECK(r.have_info);
    /* a chunk that fails gives no frame of its own: the frames before the error
     * are exactly those of the stream cut where the error lies */
    if (r.status < 0 && r.status != ML_ERR_TRUNCATED && r.status != ML_ERR_LIMIT && r.error_offset < size) {
        fuzz_result cut;
        fuzz_decoder_config(&dc, NULL);
        fuzz_decode(&dc, buf, (size_t)r.error_offset, NULL, 0, 1, &cut);
        FUZZ_CHECK(cut.frames == r.frames);
        FUZZ_CHECK(r.frames == 0 || memcmp(cut.digest, r.digest, r.frames * sizeof(uint64_t)) == 0);
        fuzz_result_free(&cut);
    }
    {
        fuzz_alloc mesh_counter;
        ml_mesh *mesh = NULL;
        ml_status ms;
        memset(&mesh_counter, 0, sizeof(mesh_counter));
        fuzz_decoder_config(&dc, &mesh_counter);
        ms = ml_mesh_create(buf, size, &dc, &mesh);
        FUZZ_CHECK((ms == ML_OK) == (mesh != NULL));
        /* what the decode found about the stream's start holds for the mesh too */
        if (ms == ML_OK) FUZZ_CHECK(r.have_info);
        if (mesh) {
            fuzz_result rm;
            fuzz_decoder_config(&dc, &counter);
            dc.mesh = mesh;
            fuzz_decode(&dc, buf, size, NULL, 0, 1, &rm);
            /* the mesh was made from this stream's first CONN, which the decode reads */
            FUZZ_CHECK(rm.uses_mesh);
            FUZZ_CHECK(rm.status == r.status && rm.frames == r.frames);
            FUZZ_CHECK(r.status >= 0 || rm.error_offset == r.error_offset);
            FUZZ_CHECK(r.frames == 0 || memcmp(rm.digest, r.digest, r.frames * sizeof(uint64_t)) == 0);
            FUZZ_CHECK(counter.live == 0 && counter.blocks == 0);
            fuzz_result_free(&rm);
            ml_mesh_destroy(mesh);
        }
        FUZZ_CHECK(mesh_counter.live == 0 && mesh_counter.blocks == 0);
    }
    {
        const ml_mesh *known = fuzz_known_mesh();
        fuzz_result rk;
        FUZZ_CHECK(known != NULL);
        fuzz_decoder_config(&dc, &counter);
        dc.mesh = known;
        fuzz_decode(&dc, buf, size, NULL, 0, 1, &rk);
        FUZZ_CHECK(counter.live == 0 && counter.blocks == 0);
        FUZZ_CHECK(counter.peak <= FUZZ_MAX_MEMORY);
        if (r.status != ML_ERR_NEED_MESH) {
            /* not a clip naming a mesh: the known one changes nothing */
            FUZZ_CHECK(rk.status == r.status && rk.frames == r.frames);
            FUZZ_CHECK(r.status >= 0 || rk.error_offset == r.error_offset);
            FUZZ_CHECK(r.frames == 0 || memcmp(rk.digest, r.digest, r.frames * sizeof(uint64_t)) == 0);
        } else {
            /* it names one: the known mesh's connectivity or none */
            FUZZ_CHECK(r.frames == 0);
            FUZZ_CHECK(rk.status != ML_ERR_NEED_MESH || !rk.uses_mesh);
        }
#ifdef FUZZ_REPLAY
        if (getenv("FUZZ_VERBOSE") && r.status == ML_ERR_NEED_MESH)
            fprintf(stderr, "decode: names a mesh; with the known one: status %d, %u frames\n", (int)rk.status,
                    rk.frames);
#endif
        fuzz_result_free(&rk);
    }
#ifdef FUZZ_REPLAY
    if (getenv("FUZZ_VERBOSE"))
        fprintf(stderr, "decode: %zu bytes -> status %d, %u frames, peak %zu bytes\n", size, (int)r.status, r.frames, counter.peak);
#endif
    fuzz_result_free(&r);
}

FUZZ_ENTRY(decode)
{
    uint8_t *buf = fuzz_copy(data, size);
    decode_one(buf, size);
    if (fuzz_fix_crcs(buf, size)) decode_one(buf, size);   /* the same with valid CRCs */
    free(buf);
    return 0;
}
