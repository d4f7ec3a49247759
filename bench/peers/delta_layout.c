/* Delta + zigzag + byte planes (see delta_layout.h). */
#include "delta_layout.h"

void delta_pack(const uint16_t *q, uint32_t V, uint32_t F, unsigned char *out)
{
    uint32_t t, i;
    int c;
    for (t = 0; t < F; t++) {
        const uint16_t *cur = q + (size_t)t * V * 3, *prev = t ? cur - (size_t)V * 3 : 0;
        unsigned char *frame = out + (size_t)t * V * 6;
        for (c = 0; c < 3; c++) {
            unsigned char *lo = frame + (size_t)c * 2 * V, *hi = lo + V;
            for (i = 0; i < V; i++) {
                uint16_t d = (uint16_t)(cur[3 * i + c] - (prev ? prev[3 * i + c] : 0));
                uint16_t z = zigzag16(d);
                lo[i] = (unsigned char)(z & 0xff);
                hi[i] = (unsigned char)(z >> 8);
            }
        }
    }
}

void delta_unpack(const unsigned char *in, uint32_t V, uint32_t F, uint16_t *q)
{
    uint32_t t, i;
    int c;
    for (t = 0; t < F; t++) {
        uint16_t *cur = q + (size_t)t * V * 3, *prev = t ? cur - (size_t)V * 3 : 0;
        const unsigned char *frame = in + (size_t)t * V * 6;
        for (c = 0; c < 3; c++) {
            const unsigned char *lo = frame + (size_t)c * 2 * V, *hi = lo + V;
            for (i = 0; i < V; i++) {
                uint16_t d = unzigzag16((uint16_t)(lo[i] | (hi[i] << 8)));
                cur[3 * i + c] = (uint16_t)((prev ? prev[3 * i + c] : 0) + d);
            }
        }
    }
}
