#include "range_coder.h"

void ml_renc_init(ml_range_encoder *e, ml_buffer *out)
{
    e->low = 0;
    e->range = 0xFFFFFFFFu;
    e->cache = 0;
    e->cache_size = 1;
    e->out = out;
}

/* Moves the top byte of low out, resolving a pending carry into the bytes held back
 * (one cached byte followed by cache_size-1 bytes of 0xFF). */
void ml_renc_shift_low(ml_range_encoder *e)
{
    if ((uint32_t)e->low < 0xFF000000u || (e->low >> 32) != 0) {
        uint8_t carry = (uint8_t)(e->low >> 32);
        uint8_t b = e->cache;
        do {
            ml_buffer_append_u8(e->out, (uint8_t)(b + carry));
            b = 0xFF;
        } while (--e->cache_size != 0);
        e->cache = (uint8_t)(e->low >> 24);
    }
    e->cache_size++;
    e->low = (e->low & 0x00FFFFFFu) << 8;
}

void ml_renc_bit(ml_range_encoder *e, ml_prob *p, int bit) { ml_renc_bit_inline(e, p, bit); }

void ml_renc_bypass(ml_range_encoder *e, uint32_t value, int nbits)
{
    while (nbits-- > 0) {
        e->range >>= 1;
        if ((value >> nbits) & 1) e->low += e->range;
        if (e->range < (1u << 24)) {
            e->range <<= 8;
            ml_renc_shift_low(e);
        }
    }
}

void ml_renc_flush(ml_range_encoder *e)
{
    int i;
    for (i = 0; i < 5; i++) ml_renc_shift_low(e);
}

void ml_rdec_init(ml_range_decoder *d, const uint8_t *data, size_t size)
{
    int i;
    d->data = data;
    d->size = size;
    d->pos = 0;
    d->overrun = 0;
    d->range = 0xFFFFFFFFu;
    d->code = 0;
    /* The encoder's first output byte is always 0 (the initial cache). */
    for (i = 0; i < 5; i++) d->code = (d->code << 8) | ml_rdec_byte(d);
}
