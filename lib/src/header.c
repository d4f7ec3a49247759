#include "header.h"

#include <string.h>
#include "bytes.h"
#include "grid.h"

void ml_header_pack(const ml_stream_info *info, uint8_t out[ML_HEAD_SIZE])
{
    ml_header_pack_flags(info, 0, out);
}

void ml_header_pack_flags(const ml_stream_info *info, uint32_t flags, uint8_t out[ML_HEAD_SIZE])
{
    int a;
    memset(out, 0, ML_HEAD_SIZE);
    ml_put_u16(out + 0, info->format_version);
    ml_put_u16(out + 2, flags);
    ml_put_u32(out + 4, info->vertex_count);
    ml_put_u32(out + 8, info->triangle_count);
    ml_put_u32(out + 12, info->fps_num);
    ml_put_u32(out + 16, info->fps_den);
    ml_put_u32(out + 20, info->frame_count);
    out[24] = (uint8_t)info->filter;
    out[25] = (uint8_t)info->levels;
    out[26] = (uint8_t)info->grid_bits;
    out[27] = (uint8_t)(info->format_version >= 3 ? info->mode : 0);
    ml_put_u32(out + 28, info->segment_gops);
    for (a = 0; a < 3; a++) ml_put_u32(out + 32 + 4 * a, ml_float_bits(info->grid_origin[a]));
    ml_put_u32(out + 44, ml_float_bits(info->grid_step));
}

static int finite_f(float v) { return v == v && v - v == 0.0f; }

ml_status ml_header_parse(const uint8_t *p, uint32_t size, ml_stream_info *info)
{
    uint32_t flags;
    return ml_header_parse_flags(p, size, info, &flags);
}

ml_status ml_header_parse_flags(const uint8_t *p, uint32_t size, ml_stream_info *info, uint32_t *flags)
{
    int a;
    *flags = 0;
    memset(info, 0, sizeof(*info));
    if (size < 2) return ML_ERR_CORRUPT;
    info->format_version = ml_get_u16(p);
    if (info->format_version == 0) return ML_ERR_CORRUPT;
    if (info->format_version > ML_FORMAT_VERSION) return ML_ERR_UNSUPPORTED;
    if (size != ML_HEAD_SIZE) return ML_ERR_CORRUPT;
    *flags = ml_get_u16(p + 2);
    if ((*flags & ~ML_HEAD_FLAGS_KNOWN) || (info->format_version < 2 && *flags) ||
        ((*flags & 2u) && (info->format_version < ML_FORMAT_VERSION_TRIANGLE_ORDER || (*flags & 1u))) ||
        (info->format_version < 3 && p[27] != 0))
        return ML_ERR_CORRUPT;  /* reserved */
    /* version 3: the mode; version 5 adds the mixed mode */
    if (p[27] > (info->format_version >= 5 ? ML_MODE_MIXED : ML_MODE_BASIS)) return ML_ERR_UNSUPPORTED;
    info->mode = (ml_mode)p[27];
    info->vertex_count = ml_get_u32(p + 4);
    info->triangle_count = ml_get_u32(p + 8);
    info->fps_num = ml_get_u32(p + 12);
    info->fps_den = ml_get_u32(p + 16);
    info->frame_count = ml_get_u32(p + 20);
    info->filter = (ml_filter)p[24];
    info->levels = p[25];
    info->grid_bits = p[26];
    info->segment_gops = ml_get_u32(p + 28);
    for (a = 0; a < 3; a++) info->grid_origin[a] = ml_bits_float(ml_get_u32(p + 32 + 4 * a));
    info->grid_step = ml_bits_float(ml_get_u32(p + 44));
    if (info->vertex_count == 0 || info->fps_num == 0 || info->fps_den == 0) return ML_ERR_CORRUPT;
    if (p[24] > 3 || info->levels > ML_MAX_LEVELS) return ML_ERR_CORRUPT;
    if (info->grid_bits < ML_MIN_GRID_BITS || info->grid_bits > ML_MAX_GRID_BITS) return ML_ERR_CORRUPT;
    for (a = 0; a < 3; a++) if (!finite_f(info->grid_origin[a])) return ML_ERR_CORRUPT;
    if (!finite_f(info->grid_step) || !(info->grid_step > 0.0f)) return ML_ERR_CORRUPT;
    /* the mixed mode's lifting segments have K GOPs (spec section 14.6) */
    if (info->mode == ML_MODE_MIXED && info->segment_gops == 0) return ML_ERR_CORRUPT;
    return ML_OK;
}
