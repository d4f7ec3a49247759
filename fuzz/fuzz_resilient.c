/* Fuzz target: resilient decoding (ml_decoder_config.resilient). The same damaged
 * stream decoded in one piece and in pieces whose sizes come from the input must give
 * exactly the same frames with the same indices, the same damage reports and the same
 * final status; indices only increase, and no frame is both delivered and reported
 * lost.
 *
 * Input: byte 0 = n (low 4 bits; bit 4 set: repair the CRCs so mutations reach the
 * parsers, else keep them so CRC damage is exercised), then n piece sizes (each
 * byte b: a piece of b + 1 bytes, cycled; n = 0: one byte at a time), then the
 * stream. */
#include "fuzz_common.h"

typedef struct damage_log {
    uint64_t hash;
    uint32_t count;
    uint32_t lost;
    fuzz_result *result;       /* the decode being logged */
} damage_log;

static void log_damage(void *user, const ml_damage *dmg)
{
    damage_log *l = (damage_log *)user;
    FUZZ_CHECK(dmg->status < 0);
    FUZZ_CHECK(dmg->resume_offset >= dmg->offset);
    l->hash = fuzz_hash(l->hash, &dmg->status, sizeof(dmg->status));
    l->hash = fuzz_hash(l->hash, &dmg->offset, sizeof(dmg->offset));
    l->hash = fuzz_hash(l->hash, &dmg->resume_offset, sizeof(dmg->resume_offset));
    l->hash = fuzz_hash(l->hash, &dmg->first_frame, sizeof(dmg->first_frame));
    l->hash = fuzz_hash(l->hash, &dmg->frame_count, sizeof(dmg->frame_count));
    l->count++;
    l->lost += dmg->frame_count;
    /* every frame delivered so far lies before the loss, every later one after it */
    FUZZ_CHECK(dmg->first_frame >= l->result->next_index);
    FUZZ_CHECK((uint64_t)dmg->first_frame + dmg->frame_count <= 0xFFFFFFFFu);
    l->result->next_index = dmg->first_frame + dmg->frame_count;
}

FUZZ_ENTRY(resilient)
{
    uint8_t *buf;
    size_t n, i;
    uint8_t pieces[16], one = 0;
    ml_decoder_config dc;
    fuzz_result whole, split;
    damage_log dw, ds;
    if (size < 1) return 0;
    n = data[0] % 16u;
    if (size < 1 + n) return 0;
    for (i = 0; i < n; i++) pieces[i] = data[1 + i];
    buf = fuzz_copy(data + 1 + n, size - 1 - n);
    if (data[0] & 0x10) fuzz_fix_crcs(buf, size - 1 - n);
    fuzz_decoder_config(&dc, NULL);
    dc.resilient = 1;
    dc.on_damage = log_damage;
    memset(&dw, 0, sizeof(dw));
    memset(&ds, 0, sizeof(ds));
    dw.result = &whole;
    ds.result = &split;
    dc.damage_user = &dw;
    fuzz_decode(&dc, buf, size - 1 - n, NULL, 0, 0, &whole);
    dc.damage_user = &ds;
    fuzz_decode(&dc, buf, size - 1 - n, n ? pieces : &one, n ? n : 1, 0, &split);
    FUZZ_CHECK(dw.count == whole.damages && dw.lost == whole.frames_lost);
    if (whole.status != split.status || whole.frames != split.frames || whole.error_offset != split.error_offset ||
        dw.hash != ds.hash || dw.count != ds.count ||
        (whole.frames && memcmp(whole.digest, split.digest, whole.frames * sizeof(uint64_t)) != 0)) {
        fprintf(stderr, "resilient pieces differ: whole status %d frames %u damages %u, split status %d frames %u damages %u\n",
                (int)whole.status, whole.frames, dw.count, (int)split.status, split.frames, ds.count);
        abort();
    }
    fuzz_result_free(&whole);
    fuzz_result_free(&split);
    free(buf);
    return 0;
}
