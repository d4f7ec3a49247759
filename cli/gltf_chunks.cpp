// Byte layout of the glTF application chunks (spec/app_chunks.md). Every number is
// little-endian; a string is a u32 byte count and that many UTF-8 bytes; gATR and
// gMAT hold a version, the size of their contents and the contents deflated by zlib.
#include "gltf_chunks.h"

#include <string.h>
#include <zlib.h>

namespace gltf_chunks {

namespace {

const uint32_t VERSION = 1;
// Contents above this size are refused (a hostile size field must not allocate).
const uint32_t MAX_RAW = 1u << 30;

struct Writer {
    std::vector<unsigned char> b;
    void u8(uint32_t v) { b.push_back((unsigned char)v); }
    void u32(uint32_t v)
    {
        for (int i = 0; i < 4; i++) b.push_back((unsigned char)(v >> (8 * i)));
    }
    void i32(int32_t v) { u32((uint32_t)v); }
    void f32(float v)
    {
        uint32_t bits;
        memcpy(&bits, &v, 4);
        u32(bits);
    }
    void str(const std::string &s)
    {
        u32((uint32_t)s.size());
        b.insert(b.end(), s.begin(), s.end());
    }
    void bytes(const std::vector<unsigned char> &v)
    {
        u32((uint32_t)v.size());
        b.insert(b.end(), v.begin(), v.end());
    }
};

struct Reader {
    const unsigned char *p;
    size_t n, pos = 0;
    bool bad = false;
    Reader(const unsigned char *data, size_t size) : p(data), n(size) {}
    bool need(size_t k)
    {
        if (bad || n - pos < k) {
            bad = true;
            return false;
        }
        return true;
    }
    uint32_t u8()
    {
        if (!need(1)) return 0;
        return p[pos++];
    }
    uint32_t u32()
    {
        if (!need(4)) return 0;
        uint32_t v = (uint32_t)p[pos] | (uint32_t)p[pos + 1] << 8 | (uint32_t)p[pos + 2] << 16 |
                     (uint32_t)p[pos + 3] << 24;
        pos += 4;
        return v;
    }
    int32_t i32() { return (int32_t)u32(); }
    float f32()
    {
        uint32_t bits = u32();
        float v;
        memcpy(&v, &bits, 4);
        return v;
    }
    std::string str()
    {
        uint32_t len = u32();
        if (!need(len)) return std::string();
        std::string s((const char *)p + pos, len);
        pos += len;
        return s;
    }
    std::vector<unsigned char> bytes()
    {
        uint32_t len = u32();
        if (!need(len)) return std::vector<unsigned char>();
        std::vector<unsigned char> v(p + pos, p + pos + len);
        pos += len;
        return v;
    }
};

std::vector<unsigned char> deflate_payload(const std::vector<unsigned char> &raw)
{
    Writer w;
    w.u32(VERSION);
    w.u32((uint32_t)raw.size());
    uLongf len = compressBound((uLong)raw.size());
    std::vector<unsigned char> z(len);
    if (compress2(z.data(), &len, raw.data(), (uLong)raw.size(), 9) != Z_OK)
        len = 0;  // cannot happen with compressBound; decode would then refuse the chunk
    z.resize(len);
    w.b.insert(w.b.end(), z.begin(), z.end());
    return w.b;
}

bool inflate_payload(const char *type, const unsigned char *data, size_t size,
                     std::vector<unsigned char> &raw, std::string &err)
{
    Reader r(data, size);
    uint32_t version = r.u32(), raw_size = r.u32();
    if (r.bad) {
        err = std::string(type) + " is shorter than its header";
        return false;
    }
    if (version != VERSION) {
        err = std::string(type) + " has version " + std::to_string(version) + " (this meshlift reads 1)";
        return false;
    }
    if (raw_size > MAX_RAW) {
        err = std::string(type) + " declares " + std::to_string(raw_size) + " bytes of contents";
        return false;
    }
    raw.resize(raw_size);
    uLongf len = raw_size;
    if (uncompress(raw.data(), &len, data + 8, (uLong)(size - 8)) != Z_OK || len != raw_size) {
        err = std::string(type) + ": its zlib data does not inflate to the declared size";
        return false;
    }
    return true;
}

}  // namespace

std::vector<unsigned char> encode_parts(const std::vector<Part> &parts)
{
    Writer w;
    w.u32(VERSION);
    w.u32((uint32_t)parts.size());
    for (const Part &p : parts) {
        w.u32(p.node);
        w.u32(p.mesh);
        w.u32(p.primitive);
        w.u32(p.first_vertex);
        w.u32(p.vertex_count);
        w.u32(p.first_index);
        w.u32(p.index_count);
        w.i32(p.material);
        w.u32(p.mode);
        w.str(p.node_name);
        w.str(p.mesh_name);
        w.str(p.material_name);
    }
    return w.b;
}

bool decode_parts(const unsigned char *data, size_t size, std::vector<Part> &parts, std::string &err)
{
    Reader r(data, size);
    uint32_t version = r.u32(), count = r.u32();
    if (!r.bad && version != VERSION) {
        err = "gPRT has version " + std::to_string(version) + " (this meshlift reads 1)";
        return false;
    }
    if (r.bad || count > size / 48) {
        err = "gPRT is too short for its part count";
        return false;
    }
    parts.assign(count, Part());
    for (Part &p : parts) {
        p.node = r.u32();
        p.mesh = r.u32();
        p.primitive = r.u32();
        p.first_vertex = r.u32();
        p.vertex_count = r.u32();
        p.first_index = r.u32();
        p.index_count = r.u32();
        p.material = r.i32();
        p.mode = r.u32();
        p.node_name = r.str();
        p.mesh_name = r.str();
        p.material_name = r.str();
    }
    if (r.bad || r.pos != size) {
        err = r.bad ? "gPRT ends inside a part" : "gPRT has bytes after its last part";
        return false;
    }
    return true;
}

std::vector<unsigned char> encode_attributes(const Attributes &a)
{
    Writer w;
    w.u32(a.vertex_count);
    w.u32((a.has_uv ? 1u : 0u) | (a.has_normals ? 2u : 0u));
    w.u32((uint32_t)a.part_flags.size());
    for (uint8_t f : a.part_flags) w.u8(f);
    if (a.has_uv)
        for (float v : a.uv) w.f32(v);
    if (a.has_normals)
        for (float v : a.normals) w.f32(v);
    return deflate_payload(w.b);
}

bool decode_attributes(const unsigned char *data, size_t size, Attributes &a, std::string &err)
{
    std::vector<unsigned char> raw;
    if (!inflate_payload("gATR", data, size, raw, err)) return false;
    Reader r(raw.data(), raw.size());
    a.vertex_count = r.u32();
    uint32_t flags = r.u32(), parts = r.u32();
    a.has_uv = (flags & 1) != 0;
    a.has_normals = (flags & 2) != 0;
    size_t per_vertex = (a.has_uv ? 8 : 0) + (a.has_normals ? 12 : 0);
    if (r.bad || (flags & ~3u) != 0 || raw.size() != 12 + (size_t)parts + per_vertex * a.vertex_count) {
        err = "gATR's contents do not match their vertex and part counts";
        return false;
    }
    a.part_flags.resize(parts);
    for (uint32_t i = 0; i < parts; i++) a.part_flags[i] = (uint8_t)r.u8();
    a.uv.assign(a.has_uv ? 2 * (size_t)a.vertex_count : 0, 0.0f);
    for (float &v : a.uv) v = r.f32();
    a.normals.assign(a.has_normals ? 3 * (size_t)a.vertex_count : 0, 0.0f);
    for (float &v : a.normals) v = r.f32();
    return !r.bad;
}

std::vector<unsigned char> encode_materials(const std::vector<Material> &materials,
                                            const std::vector<Image> &images)
{
    Writer w;
    w.u32((uint32_t)materials.size());
    for (const Material &m : materials) {
        w.str(m.name);
        for (float v : m.base_color) w.f32(v);
        w.f32(m.metallic);
        w.f32(m.roughness);
        for (float v : m.emissive) w.f32(v);
        w.u32(m.alpha_mode);
        w.f32(m.alpha_cutoff);
        w.u32(m.double_sided);
        w.i32(m.image);
        w.u32(m.mag_filter);
        w.u32(m.min_filter);
        w.u32(m.wrap_s);
        w.u32(m.wrap_t);
    }
    w.u32((uint32_t)images.size());
    for (const Image &im : images) {
        w.str(im.mime);
        w.str(im.name);
        w.bytes(im.bytes);
    }
    return deflate_payload(w.b);
}

bool decode_materials(const unsigned char *data, size_t size, std::vector<Material> &materials,
                      std::vector<Image> &images, std::string &err)
{
    std::vector<unsigned char> raw;
    if (!inflate_payload("gMAT", data, size, raw, err)) return false;
    Reader r(raw.data(), raw.size());
    uint32_t count = r.u32();
    if (r.bad || count > raw.size() / 68) {
        err = "gMAT is too short for its material count";
        return false;
    }
    materials.assign(count, Material());
    for (Material &m : materials) {
        m.name = r.str();
        for (float &v : m.base_color) v = r.f32();
        m.metallic = r.f32();
        m.roughness = r.f32();
        for (float &v : m.emissive) v = r.f32();
        m.alpha_mode = r.u32();
        m.alpha_cutoff = r.f32();
        m.double_sided = r.u32();
        m.image = r.i32();
        m.mag_filter = r.u32();
        m.min_filter = r.u32();
        m.wrap_s = r.u32();
        m.wrap_t = r.u32();
    }
    uint32_t image_count = r.u32();
    if (r.bad || image_count > raw.size() / 12) {
        err = "gMAT is too short for its image count";
        return false;
    }
    images.assign(image_count, Image());
    for (Image &im : images) {
        im.mime = r.str();
        im.name = r.str();
        im.bytes = r.bytes();
    }
    if (r.bad || r.pos != raw.size()) {
        err = r.bad ? "gMAT ends inside a material or image" : "gMAT has bytes after its last image";
        return false;
    }
    for (const Material &m : materials)
        if (m.image < -1 || m.image >= (int32_t)image_count || m.alpha_mode > 2) {
            err = "gMAT: material '" + m.name + "' has an image index or alpha mode out of range";
            return false;
        }
    return true;
}

}  // namespace gltf_chunks
