/* Frame-to-frame deltas of quantized positions laid out for a general-purpose
 * compressor: frame 0 against zero, every later frame against the previous one,
 * each delta taken modulo 2^16 and zigzagged (small magnitudes -> small numbers),
 * and within a frame one plane per axis, each split into a plane of low bytes and a
 * plane of high bytes (LZ and context models find the runs of zero high bytes). */
#ifndef DELTA_LAYOUT_H
#define DELTA_LAYOUT_H

#include <stddef.h>
#include <stdint.h>

/* q holds F frames of V * 3 grid coordinates; out receives F * V * 6 bytes. */
void delta_pack(const uint16_t *q, uint32_t V, uint32_t F, unsigned char *out);

/* The inverse: bytes back to F frames of grid coordinates. */
void delta_unpack(const unsigned char *in, uint32_t V, uint32_t F, uint16_t *q);

static inline uint16_t zigzag16(uint16_t d)
{
    int16_t s = (int16_t)d;
    return (uint16_t)(((uint16_t)s << 1) ^ (uint16_t)(s >> 15));
}
static inline uint16_t unzigzag16(uint16_t z)
{
    return (uint16_t)((z >> 1) ^ (uint16_t)-(int16_t)(z & 1));
}

#endif
