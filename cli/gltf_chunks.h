// The glTF application chunks gPRT, gATR and gMAT (spec/app_chunks.md): their
// contents as C++ structures, and the exact byte layout both ways. Internal to
// cli/gltf_*.cpp.
#ifndef GLTF_CHUNKS_H
#define GLTF_CHUNKS_H

#include <stddef.h>
#include <stdint.h>

#include <string>
#include <vector>

namespace gltf_chunks {

// One row of gPRT: a triangle primitive of one mesh instance.
struct Part {
    uint32_t node = 0, mesh = 0, primitive = 0;
    uint32_t first_vertex = 0, vertex_count = 0;
    uint32_t first_index = 0, index_count = 0;   // into the stream's triangle list (3 per triangle)
    int32_t material = -1;                       // into gMAT's materials, -1: none
    uint32_t mode = 4;                           // the source primitive's mode (4, 5 or 6)
    std::string node_name, mesh_name, material_name;
};

// gATR: per-vertex static attributes.
struct Attributes {
    uint32_t vertex_count = 0;
    std::vector<uint8_t> part_flags;  // per part: bit 0 TEXCOORD_0, bit 1 NORMAL
    bool has_uv = false, has_normals = false;
    std::vector<float> uv;            // 2 per vertex when has_uv
    std::vector<float> normals;       // 3 per vertex when has_normals
};

enum { PART_UV = 1, PART_NORMAL = 2 };

struct Material {
    std::string name;
    float base_color[4] = {1, 1, 1, 1};
    float metallic = 1, roughness = 1;
    float emissive[3] = {0, 0, 0};
    uint32_t alpha_mode = 0;          // 0 OPAQUE, 1 MASK, 2 BLEND
    float alpha_cutoff = 0.5f;
    uint32_t double_sided = 0;
    int32_t image = -1;               // base colour texture: index into the images, -1 none
    uint32_t mag_filter = 0, min_filter = 0, wrap_s = 10497, wrap_t = 10497;
};

struct Image {
    std::string mime, name;
    std::vector<unsigned char> bytes; // the encoded image file (PNG, JPEG, ...)
};

std::vector<unsigned char> encode_parts(const std::vector<Part> &parts);
bool decode_parts(const unsigned char *data, size_t size, std::vector<Part> &parts, std::string &err);

std::vector<unsigned char> encode_attributes(const Attributes &attributes);
bool decode_attributes(const unsigned char *data, size_t size, Attributes &attributes,
                       std::string &err);

std::vector<unsigned char> encode_materials(const std::vector<Material> &materials,
                                            const std::vector<Image> &images);
bool decode_materials(const unsigned char *data, size_t size, std::vector<Material> &materials,
                      std::vector<Image> &images, std::string &err);

}  // namespace gltf_chunks

#endif
