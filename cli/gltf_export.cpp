// glTF 2.0 export of a decoded animation (see gltf_io.h). Each part of the gPRT
// table (or the whole mesh, without it) becomes a node with a mesh of one
// primitive: POSITION is the first frame, NORMAL the first frame's normals (kept
// ones from gATR, else recomputed: area-weighted face normals), TEXCOORD_0 from
// gATR, the material from gMAT. Frame k is morph target k (POSITION deltas from the
// first frame), and one animation sets the weights one-hot at time k / fps with
// STEP interpolation, so a viewer shows exactly the decoded frames at the stream's
// rate.
#include "gltf_io.h"

extern "C" {
#include "cli_common.h"
#include "staged_output.h"
}
#include "gltf_chunks.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using gltf_chunks::Part;

struct gltf_writer {
    staged_output staged;
    bool binary = true;
    uint32_t vertex_count = 0;
    std::vector<uint32_t> triangles;
    uint32_t fps_num = 30, fps_den = 1;
    std::vector<float> frames;  // every frame, 3 per vertex
    uint32_t frame_count = 0;
    std::vector<unsigned char> parts_chunk, attr_chunk, mat_chunk;
    bool has_parts = false, has_attr = false, has_mat = false;
};

namespace {

// Above this many frames the animation's one-hot weights are a sparse accessor
// (dense, F x F floats grow quadratically: 256 frames are 256 KB).
const uint32_t SPARSE_WEIGHTS_FROM = 256;

struct Failure {
    std::string message;
};

[[noreturn]] void fail(const std::string &m) { throw Failure{m}; }

struct Builder {
    tinygltf::Model model;
    std::vector<unsigned char> &bin() { return model.buffers[0].data; }

    Builder()
    {
        model.asset.version = "2.0";
        model.asset.generator = "meshlift";
        model.buffers.emplace_back();
    }

    int view(const void *data, size_t size, int target)
    {
        std::vector<unsigned char> &b = bin();
        while (b.size() % 4) b.push_back(0);
        tinygltf::BufferView v;
        v.buffer = 0;
        v.byteOffset = b.size();
        v.byteLength = size;
        v.target = target;
        const unsigned char *p = (const unsigned char *)data;
        b.insert(b.end(), p, p + size);
        model.bufferViews.push_back(v);
        return (int)model.bufferViews.size() - 1;
    }

    // A float accessor of count elements of `comps` components, with min and max.
    int floats(const std::vector<float> &v, int comps, int type, int target, bool bounds)
    {
        tinygltf::Accessor a;
        a.bufferView = view(v.data(), v.size() * sizeof(float), target);
        a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        a.count = v.size() / comps;
        a.type = type;
        if (bounds) {
            a.minValues.assign(comps, 0.0);
            a.maxValues.assign(comps, 0.0);
            for (size_t i = 0; i < a.count; i++)
                for (int c = 0; c < comps; c++) {
                    double x = v[i * comps + c];
                    if (i == 0 || x < a.minValues[c]) a.minValues[c] = x;
                    if (i == 0 || x > a.maxValues[c]) a.maxValues[c] = x;
                }
        }
        model.accessors.push_back(a);
        return (int)model.accessors.size() - 1;
    }

    int indices(const std::vector<uint32_t> &idx, uint32_t vertex_count)
    {
        tinygltf::Accessor a;
        if (vertex_count <= 65535) {
            std::vector<uint16_t> s(idx.begin(), idx.end());
            a.bufferView = view(s.data(), s.size() * 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
            a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
        } else {
            a.bufferView = view(idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
            a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        }
        a.count = idx.size();
        a.type = TINYGLTF_TYPE_SCALAR;
        model.accessors.push_back(a);
        return (int)model.accessors.size() - 1;
    }
};

// Area-weighted vertex normals of a frame over some triangles (local numbering).
std::vector<float> vertex_normals(const float *xyz, uint32_t vc, const std::vector<uint32_t> &tri)
{
    std::vector<double> acc(3 * (size_t)vc, 0.0);
    for (size_t t = 0; t + 2 < tri.size(); t += 3) {
        const float *a = xyz + 3 * (size_t)tri[t], *b = xyz + 3 * (size_t)tri[t + 1], *c = xyz + 3 * (size_t)tri[t + 2];
        double e1[3], e2[3], n[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = (double)b[k] - a[k];
            e2[k] = (double)c[k] - a[k];
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        for (int j = 0; j < 3; j++)
            for (int k = 0; k < 3; k++) acc[3 * (size_t)tri[t + j] + k] += n[k];
    }
    std::vector<float> out(3 * (size_t)vc);
    for (size_t v = 0; v < vc; v++) {
        double l = std::sqrt(acc[3 * v] * acc[3 * v] + acc[3 * v + 1] * acc[3 * v + 1] + acc[3 * v + 2] * acc[3 * v + 2]);
        for (int k = 0; k < 3; k++) out[3 * v + k] = l > 0 ? (float)(acc[3 * v + k] / l) : (k == 1 ? 1.0f : 0.0f);
    }
    return out;
}

void build(gltf_writer *w, Builder &b)
{
    std::vector<Part> parts;
    std::string why;
    if (w->has_parts) {
        if (!gltf_chunks::decode_parts(w->parts_chunk.data(), w->parts_chunk.size(), parts, why))
            fail("the stream's parts table is malformed: " + why);
        uint64_t v = 0, ix = 0;
        for (size_t i = 0; i < parts.size(); i++) {
            const Part &p = parts[i];
            if (p.first_vertex != v || p.first_index != ix || p.index_count % 3 ||
                (uint64_t)p.vertex_count + v > w->vertex_count || (uint64_t)p.index_count + ix > w->triangles.size())
                fail("the stream's parts table does not tile its vertices and triangles (part " + std::to_string(i) + ")");
            for (uint32_t k = 0; k < p.index_count; k++) {
                uint32_t t = w->triangles[p.first_index + k];
                if (t < p.first_vertex || t - p.first_vertex >= p.vertex_count)
                    fail("part " + std::to_string(i) + " has a triangle outside its vertex range");
            }
            v += p.vertex_count;
            ix += p.index_count;
        }
        if (v != w->vertex_count || ix != w->triangles.size())
            fail("the stream's parts table does not cover all its vertices and triangles");
    } else {
        Part p;
        p.vertex_count = w->vertex_count;
        p.index_count = (uint32_t)w->triangles.size();
        p.mesh_name = "meshlift";
        p.node_name = "meshlift";
        parts.push_back(p);
    }
    gltf_chunks::Attributes at;
    if (w->has_attr) {
        if (!gltf_chunks::decode_attributes(w->attr_chunk.data(), w->attr_chunk.size(), at, why))
            fail("the stream's attribute chunk is malformed: " + why);
        if (at.vertex_count != w->vertex_count || at.part_flags.size() != parts.size())
            fail("the stream's attribute chunk is for another mesh (vertex or part count differs)");
    }
    std::vector<gltf_chunks::Material> mats;
    std::vector<gltf_chunks::Image> images;
    if (w->has_mat && !gltf_chunks::decode_materials(w->mat_chunk.data(), w->mat_chunk.size(), mats, images, why))
        fail("the stream's material chunk is malformed: " + why);

    // Images, textures, materials.
    for (const gltf_chunks::Image &im : images) {
        tinygltf::Image gi;
        gi.name = im.name;
        gi.mimeType = im.mime;
        gi.bufferView = b.view(im.bytes.data(), im.bytes.size(), 0);
        b.model.images.push_back(gi);
    }
    for (const gltf_chunks::Material &m : mats) {
        tinygltf::Material gm;
        gm.name = m.name;
        gm.pbrMetallicRoughness.baseColorFactor.assign(m.base_color, m.base_color + 4);
        gm.pbrMetallicRoughness.metallicFactor = m.metallic;
        gm.pbrMetallicRoughness.roughnessFactor = m.roughness;
        gm.emissiveFactor.assign(m.emissive, m.emissive + 3);
        gm.alphaMode = m.alpha_mode == 1 ? "MASK" : m.alpha_mode == 2 ? "BLEND" : "OPAQUE";
        gm.alphaCutoff = m.alpha_cutoff;
        gm.doubleSided = m.double_sided != 0;
        if (m.image >= 0) {
            tinygltf::Sampler s;
            s.magFilter = m.mag_filter ? (int)m.mag_filter : -1;
            s.minFilter = m.min_filter ? (int)m.min_filter : -1;
            s.wrapS = (int)m.wrap_s;
            s.wrapT = (int)m.wrap_t;
            b.model.samplers.push_back(s);
            tinygltf::Texture t;
            t.source = m.image;
            t.sampler = (int)b.model.samplers.size() - 1;
            b.model.textures.push_back(t);
            gm.pbrMetallicRoughness.baseColorTexture.index = (int)b.model.textures.size() - 1;
        }
        b.model.materials.push_back(gm);
    }
    int default_material = -1;
    for (const Part &p : parts)
        if (p.material < 0 || (size_t)p.material >= mats.size()) {
            tinygltf::Material gm;
            gm.name = "meshlift default";
            gm.pbrMetallicRoughness.baseColorFactor = {0.8, 0.8, 0.8, 1.0};
            gm.pbrMetallicRoughness.metallicFactor = 0.0;
            gm.pbrMetallicRoughness.roughnessFactor = 0.8;
            b.model.materials.push_back(gm);
            default_material = (int)b.model.materials.size() - 1;
            break;
        }

    const uint32_t F = w->frame_count;
    const float *base = w->frames.data();
    b.model.scenes.emplace_back();
    b.model.defaultScene = 0;
    for (size_t pi = 0; pi < parts.size(); pi++) {
        const Part &p = parts[pi];
        const uint32_t vc = p.vertex_count, fv = p.first_vertex;
        std::vector<uint32_t> idx(w->triangles.begin() + p.first_index,
                                  w->triangles.begin() + p.first_index + p.index_count);
        for (uint32_t &i : idx) i -= fv;
        tinygltf::Primitive prim;
        prim.mode = TINYGLTF_MODE_TRIANGLES;
        std::vector<float> pos(base + 3 * (size_t)fv, base + 3 * ((size_t)fv + vc));
        prim.attributes["POSITION"] = b.floats(pos, 3, TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
        std::vector<float> nrm;
        if (at.has_normals && (at.part_flags[pi] & gltf_chunks::PART_NORMAL))
            nrm.assign(at.normals.begin() + 3 * (size_t)fv, at.normals.begin() + 3 * ((size_t)fv + vc));
        else
            nrm = vertex_normals(pos.data(), vc, idx);
        prim.attributes["NORMAL"] = b.floats(nrm, 3, TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER, false);
        if (at.has_uv && (at.part_flags[pi] & gltf_chunks::PART_UV)) {
            std::vector<float> uv(at.uv.begin() + 2 * (size_t)fv, at.uv.begin() + 2 * ((size_t)fv + vc));
            prim.attributes["TEXCOORD_0"] = b.floats(uv, 2, TINYGLTF_TYPE_VEC2, TINYGLTF_TARGET_ARRAY_BUFFER, false);
        }
        if (!idx.empty())
            prim.indices = b.indices(idx, vc);
        else
            prim.mode = TINYGLTF_MODE_POINTS;  // a part without triangles (all degenerate)
        prim.material = (p.material >= 0 && (size_t)p.material < mats.size()) ? p.material : default_material;
        if (F > 1) {
            std::vector<float> delta(3 * (size_t)vc);
            for (uint32_t f = 0; f < F; f++) {
                const float *fr = base + (size_t)f * 3 * w->vertex_count + 3 * (size_t)fv;
                for (size_t i = 0; i < 3 * (size_t)vc; i++) delta[i] = fr[i] - pos[i];
                std::map<std::string, int> target;
                target["POSITION"] = b.floats(delta, 3, TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
                prim.targets.push_back(target);
            }
        }
        // The primitives of one mesh instance stay one mesh.
        if (w->has_parts && pi > 0 && parts[pi - 1].node == p.node && parts[pi - 1].mesh == p.mesh) {
            b.model.meshes.back().primitives.push_back(prim);
            continue;
        }
        tinygltf::Mesh mesh;
        mesh.name = p.mesh_name;
        mesh.primitives.push_back(prim);
        if (F > 1) mesh.weights.assign(F, 0.0);
        b.model.meshes.push_back(mesh);
        tinygltf::Node node;
        node.name = p.node_name.empty() ? "part " + std::to_string(pi) : p.node_name;
        node.mesh = (int)b.model.meshes.size() - 1;
        b.model.nodes.push_back(node);
        b.model.scenes[0].nodes.push_back((int)b.model.nodes.size() - 1);
    }
    if (F > 1) {
        std::vector<float> times(F);
        for (uint32_t f = 0; f < F; f++) times[f] = (float)((double)f * w->fps_den / w->fps_num);
        tinygltf::Animation an;
        an.name = "meshlift frames";
        tinygltf::AnimationSampler s;
        s.input = b.floats(times, 1, TINYGLTF_TYPE_SCALAR, 0, true);
        if (F <= SPARSE_WEIGHTS_FROM) {
            std::vector<float> weights((size_t)F * F, 0.0f);
            for (uint32_t f = 0; f < F; f++) weights[(size_t)f * F + f] = 1.0f;
            s.output = b.floats(weights, 1, TINYGLTF_TYPE_SCALAR, 0, false);
        } else {
            // F x F one-hot weights as a sparse accessor: zeros, and a 1 at k * F + k
            // (4 bytes per frame instead of 4 F).
            std::vector<uint32_t> at(F);
            std::vector<float> ones(F, 1.0f);
            for (uint32_t f = 0; f < F; f++) at[f] = f * F + f;
            tinygltf::Accessor a;
            a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
            a.type = TINYGLTF_TYPE_SCALAR;
            a.count = (size_t)F * F;
            a.sparse.isSparse = true;
            a.sparse.count = (int)F;
            a.sparse.indices.bufferView = b.view(at.data(), at.size() * 4, 0);
            a.sparse.indices.byteOffset = 0;
            a.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
            a.sparse.values.bufferView = b.view(ones.data(), ones.size() * 4, 0);
            a.sparse.values.byteOffset = 0;
            b.model.accessors.push_back(a);
            s.output = (int)b.model.accessors.size() - 1;
        }
        s.interpolation = "STEP";
        an.samplers.push_back(s);
        for (size_t n = 0; n < b.model.nodes.size(); n++) {
            tinygltf::AnimationChannel c;
            c.sampler = 0;
            c.target_node = (int)n;
            c.target_path = "weights";
            an.channels.push_back(c);
        }
        b.model.animations.push_back(an);
    }
}

}  // namespace

extern "C" {

int gltf_writer_open(const char *path, int force, uint32_t vertex_count, const uint32_t *triangles,
                     uint32_t triangle_count, uint32_t fps_num, uint32_t fps_den,
                     gltf_writer **out, char *err, size_t errlen)
{
    *out = nullptr;
    gltf_writer *w;
    try {
        w = new gltf_writer;
        w->vertex_count = vertex_count;
        w->triangles.assign(triangles, triangles + 3 * (size_t)triangle_count);
    } catch (const std::exception &) {
        cli_set_error(err, errlen, "%s: out of memory", path);
        return -1;
    }
    w->binary = !cli_has_extension(path, ".gltf");
    if (fps_num && fps_den) {
        w->fps_num = fps_num;
        w->fps_den = fps_den;
    }
    memset(&w->staged, 0, sizeof w->staged);
    if (staged_output_begin(&w->staged, path, 0, force, err, errlen) != 0) {
        delete w;
        return -1;
    }
    *out = w;
    return 0;
}

int gltf_writer_chunk(gltf_writer *w, const char type[4], const void *data, size_t size)
{
    const unsigned char *p = (const unsigned char *)data;
    std::vector<unsigned char> *dst = nullptr;
    if (memcmp(type, GLTF_CHUNK_PARTS, 4) == 0) { dst = &w->parts_chunk; w->has_parts = true; }
    else if (memcmp(type, GLTF_CHUNK_ATTRIBUTES, 4) == 0) { dst = &w->attr_chunk; w->has_attr = true; }
    else if (memcmp(type, GLTF_CHUNK_MATERIALS, 4) == 0) { dst = &w->mat_chunk; w->has_mat = true; }
    if (dst) dst->assign(p, p + size);
    return 0;
}

int gltf_writer_frame(gltf_writer *w, const float *xyz, char *err, size_t errlen)
{
    try {
        w->frames.insert(w->frames.end(), xyz, xyz + 3 * (size_t)w->vertex_count);
    } catch (const std::exception &) {
        cli_set_error(err, errlen, "%s: out of memory at frame %lu", w->staged.final_path,
                      (unsigned long)w->frame_count);
        return -1;
    }
    w->frame_count++;
    return 0;
}

uint32_t gltf_writer_frames_written(const gltf_writer *w) { return w->frame_count; }

int gltf_writer_finish(gltf_writer *w, char *err, size_t errlen)
{
    int status = -1;
    try {
        if (w->frame_count == 0) fail("no frames to write");
        Builder b;
        build(w, b);
        tinygltf::TinyGLTF writer;
        std::ofstream file(w->staged.temp_path, std::ios::binary | std::ios::trunc);
        if (!file) fail(std::string("cannot write the temporary file: ") + strerror(errno));
        if (!writer.WriteGltfSceneToStream(&b.model, file, !w->binary, w->binary)) fail("tinygltf could not write the file");
        file.close();
        if (!file) fail("write error");
        status = staged_output_commit(&w->staged, err, errlen);
    } catch (const Failure &f) {
        cli_set_error(err, errlen, "%s: %s", w->staged.final_path, f.message.c_str());
    } catch (const std::exception &e) {
        cli_set_error(err, errlen, "%s: %s", w->staged.final_path, e.what());
    }
    gltf_writer_abort(w);
    return status;
}

void gltf_writer_abort(gltf_writer *w)
{
    if (!w) return;
    staged_output_abort(&w->staged);
    delete w;
}

}  // extern "C"
