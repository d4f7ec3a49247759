#include "chunk.h"

#include <string.h>
#include <zlib.h>
#include "bytes.h"

/* Non-ASCII first byte (catches 7-bit transports), the name, then CR LF, EOF and LF
 * (catch newline translation and accidental text-mode reads), as in PNG. */
const uint8_t ml_signature[ML_SIGNATURE_SIZE] = { 0x8A, 'M', 'L', 'F', 0x0D, 0x0A, 0x1A, 0x0A };

static uint32_t chunk_crc(const char type[4], const uint8_t *payload, uint32_t size)
{
    uLong c = crc32(0L, Z_NULL, 0);
    c = crc32(c, (const Bytef *)type, 4);
    /* zlib takes uInt lengths; a chunk payload is below 2^32 but feed it in pieces */
    while (size > 0) {
        uInt n = size > 0x40000000u ? 0x40000000u : (uInt)size;
        c = crc32(c, payload, n);
        payload += n;
        size -= n;
    }
    return (uint32_t)c;
}

ml_status ml_chunk_write_zeros(ml_write_fn write, void *user, const char type[4], uint32_t size)
{
    static const uint8_t zeros[1024];
    uint8_t head[8], tail[4];
    uLong c = crc32(0L, Z_NULL, 0);
    uint32_t left;
    c = crc32(c, (const Bytef *)type, 4);
    for (left = size; left > 0;) {
        uInt n = left > sizeof(zeros) ? (uInt)sizeof(zeros) : (uInt)left;
        c = crc32(c, zeros, n);
        left -= n;
    }
    ml_put_u32(head, size);
    memcpy(head + 4, type, 4);
    ml_put_u32(tail, (uint32_t)c);
    if (write(user, head, 8) != 0) return ML_ERR_WRITE;
    for (left = size; left > 0;) {
        uint32_t n = left > sizeof(zeros) ? (uint32_t)sizeof(zeros) : left;
        if (write(user, zeros, n) != 0) return ML_ERR_WRITE;
        left -= n;
    }
    if (write(user, tail, 4) != 0) return ML_ERR_WRITE;
    return ML_OK;
}

int ml_chunk_type_valid(const char type[4])
{
    int i;
    for (i = 0; i < 4; i++) {
        char ch = type[i];
        if (!((ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9'))) return 0;
    }
    return 1;
}

ml_status ml_chunk_write(ml_write_fn write, void *user, const char type[4],
                         const uint8_t *payload, uint32_t size)
{
    uint8_t head[8], tail[4];
    ml_put_u32(head, size);
    memcpy(head + 4, type, 4);
    ml_put_u32(tail, chunk_crc(type, payload, size));
    if (write(user, head, 8) != 0) return ML_ERR_WRITE;
    if (size && write(user, payload, size) != 0) return ML_ERR_WRITE;
    if (write(user, tail, 4) != 0) return ML_ERR_WRITE;
    return ML_OK;
}

void ml_chunk_reader_init(ml_chunk_reader *r, const ml_allocator *a, uint32_t max_length)
{
    memset(r, 0, sizeof(*r));
    r->state = ML_CHUNK_SIGNATURE;
    r->max_length = max_length;
    ml_buffer_init(&r->payload, a);
}

void ml_chunk_reader_free(ml_chunk_reader *r) { ml_buffer_free(&r->payload); }

int ml_chunk_reader_take_failed(const ml_chunk_reader *r, ml_buffer *out)
{
    const uint64_t total = r->offset - r->chunk_offset;
    uint8_t head[8];
    uint64_t rest;
    size_t from_payload;
    if (total < 8) return 1;   /* nothing beyond a partial header */
    ml_put_u32(head, r->length);
    memcpy(head + 4, r->type, 4);
    ml_buffer_append(out, head + 1, 7);
    rest = total - 8;
    from_payload = rest < r->payload.size ? (size_t)rest : r->payload.size;
    if (from_payload) ml_buffer_append(out, r->payload.data, from_payload);
    rest -= from_payload;
    /* the CRC bytes, still in head[] when the CRC did not match */
    if (rest > 0) ml_buffer_append(out, r->head, rest > 4 ? 4 : (size_t)rest);
    return !out->failed;
}

void ml_chunk_reader_restart(ml_chunk_reader *r, uint64_t offset)
{
    const ml_allocator *a = r->payload.allocator;
    r->state = ML_CHUNK_HEADER;
    r->head_fill = 0;
    ml_buffer_free(&r->payload);   /* a damaged length may have made it huge */
    ml_buffer_init(&r->payload, a);
    r->offset = offset;
    r->chunk_offset = offset;
}

int ml_chunk_reader_at_boundary(const ml_chunk_reader *r)
{
    return r->state == ML_CHUNK_HEADER && r->head_fill == 0;
}

/* Copies up to need - head_fill bytes into head; returns nonzero when full. */
static int collect(ml_chunk_reader *r, uint32_t need, const uint8_t *data, size_t size, size_t *pos)
{
    while (r->head_fill < need && *pos < size) r->head[r->head_fill++] = data[(*pos)++];
    return r->head_fill == need;
}

ml_status ml_chunk_reader_feed(ml_chunk_reader *r, const uint8_t *data, size_t size,
                               size_t *used, int *done)
{
    size_t pos = 0;
    *done = 0;
    while (pos < size && !*done) {
        switch (r->state) {
        case ML_CHUNK_SIGNATURE: {
            size_t before = pos;
            int full = collect(r, ML_SIGNATURE_SIZE, data, size, &pos);
            /* reject as soon as a byte differs, not only after all eight */
            if (memcmp(r->head, ml_signature, r->head_fill) != 0) {
                r->offset += pos - before;
                *used = pos;
                return ML_ERR_BAD_SIGNATURE;
            }
            r->offset += pos - before;
            if (full) { r->state = ML_CHUNK_HEADER; r->head_fill = 0; }
            break;
        }
        case ML_CHUNK_HEADER: {
            size_t before = pos;
            int full;
            if (r->head_fill == 0) r->chunk_offset = r->offset;
            full = collect(r, 8, data, size, &pos);
            r->offset += pos - before;
            if (full) {
                r->length = ml_get_u32(r->head);
                memcpy(r->type, r->head + 4, 4);
                r->head_fill = 0;
                if (!ml_chunk_type_valid(r->type)) { *used = pos; return ML_ERR_CORRUPT; }
                if (r->length > r->max_length) { *used = pos; return ML_ERR_LIMIT; }
                r->payload.size = 0;
                r->state = r->length ? ML_CHUNK_PAYLOAD : ML_CHUNK_CRC;
            }
            break;
        }
        case ML_CHUNK_PAYLOAD: {
            size_t want = r->length - r->payload.size, take = size - pos < want ? size - pos : want;
            ml_buffer_append(&r->payload, data + pos, take);
            if (r->payload.failed) { *used = pos; return ML_ERR_OUT_OF_MEMORY; }
            pos += take;
            r->offset += take;
            if (r->payload.size == r->length) r->state = ML_CHUNK_CRC;
            break;
        }
        case ML_CHUNK_CRC: {
            size_t before = pos;
            int full = collect(r, 4, data, size, &pos);
            r->offset += pos - before;
            if (full) {
                uint32_t want = ml_get_u32(r->head);
                r->head_fill = 0;
                r->state = ML_CHUNK_HEADER;
                if (want != chunk_crc(r->type, r->payload.data, r->length)) { *used = pos; return ML_ERR_BAD_CRC; }
                *done = 1;
            }
            break;
        }
        }
    }
    *used = pos;
    return ML_OK;
}
