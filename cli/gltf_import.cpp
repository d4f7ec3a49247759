// glTF 2.0 import: loads a .gltf/.glb with tinygltf and bakes one animation of one
// scene into frames of a single vertex set (see gltf_io.h). Evaluation follows the
// glTF 2.0 specification: local transforms from matrix or TRS, animated channels
// (STEP, LINEAR with spherical linear interpolation of rotations along the shorter
// arc, CUBICSPLINE Hermite with tangents scaled by the key interval), global
// transforms down the node hierarchy, morph targets (POSITION deltas weighted by the
// node's, else the mesh's, else zero weights, or the animated ones), then linear
// blend skinning with the joints' global transforms times their inverse bind
// matrices (the skinned mesh node's own transform is ignored, as the spec says).
#include "gltf_io.h"

extern "C" {
#include "cli_common.h"
}
#include "gltf_chunks.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

using tinygltf::Model;
using gltf_chunks::Part;

struct Mat4 {
    double m[16];  // column-major, as glTF stores matrices
    static Mat4 identity()
    {
        Mat4 r;
        for (int i = 0; i < 16; i++) r.m[i] = (i % 5 == 0) ? 1.0 : 0.0;
        return r;
    }
    double &at(int row, int col) { return m[col * 4 + row]; }
    double at(int row, int col) const { return m[col * 4 + row]; }
};

Mat4 mul(const Mat4 &a, const Mat4 &b)
{
    Mat4 r;
    for (int c = 0; c < 4; c++)
        for (int rr = 0; rr < 4; rr++) {
            double s = 0;
            for (int k = 0; k < 4; k++) s += a.at(rr, k) * b.at(k, c);
            r.at(rr, c) = s;
        }
    return r;
}

// T * R * S for a translation, a unit quaternion (x, y, z, w) and a scale.
Mat4 trs(const double t[3], const double q[4], const double s[3])
{
    double x = q[0], y = q[1], z = q[2], w = q[3];
    Mat4 r = Mat4::identity();
    r.at(0, 0) = (1 - 2 * (y * y + z * z)) * s[0];
    r.at(1, 0) = (2 * (x * y + z * w)) * s[0];
    r.at(2, 0) = (2 * (x * z - y * w)) * s[0];
    r.at(0, 1) = (2 * (x * y - z * w)) * s[1];
    r.at(1, 1) = (1 - 2 * (x * x + z * z)) * s[1];
    r.at(2, 1) = (2 * (y * z + x * w)) * s[1];
    r.at(0, 2) = (2 * (x * z + y * w)) * s[2];
    r.at(1, 2) = (2 * (y * z - x * w)) * s[2];
    r.at(2, 2) = (1 - 2 * (x * x + y * y)) * s[2];
    r.at(0, 3) = t[0];
    r.at(1, 3) = t[1];
    r.at(2, 3) = t[2];
    return r;
}

enum Path { PATH_T, PATH_R, PATH_S, PATH_W };
enum Interp { INTERP_LINEAR, INTERP_STEP, INTERP_CUBIC };

struct Channel {
    int node = 0;
    Path path = PATH_T;
    Interp interp = INTERP_LINEAR;
    int width = 0;               // components per value
    std::vector<double> times;
    std::vector<double> values;  // per key: width values, or in-tangent, value, out-tangent
};

// Per part: the static data the evaluation needs, in the primitive's own numbering.
struct PartData {
    Part info;
    int skin = -1;
    std::vector<double> pos, nrm;                 // 3 per vertex (nrm empty unless kept)
    std::vector<std::vector<double>> targets;     // POSITION deltas per morph target (may be empty)
    std::vector<std::vector<double>> ntargets;    // NORMAL deltas per target (kept normals only)
    std::vector<int> joints;                      // influences per vertex: joints and weights
    std::vector<double> weights;
    int influences = 0;
    std::vector<double> uv;                       // 2 per vertex, or empty
};

struct NodeState {
    double t[3], r[4], s[3];
    std::vector<double> w;
};

}  // namespace

struct gltf_scene {
    std::string name;  // the file as shown in messages
    Model model;
    std::vector<PartData> parts;
    std::vector<uint32_t> triangles;
    uint32_t vertex_count = 0;
    std::vector<Channel> channels;
    std::vector<int> parent;
    std::vector<std::vector<double>> ibm;  // per skin: 16 per joint, or empty (identity)
    bool draco_required = false, meshopt_required = false;
    std::string animation_name;
    double t_start = 0, t_end = 0;
    uint32_t fps_num = 30, fps_den = 1, frames = 1;
    std::vector<std::vector<unsigned char>> chunk_data;
    std::vector<std::string> chunk_type;
    // scratch
    std::vector<NodeState> state;
    std::vector<Mat4> global;
    std::vector<char> global_done;
};

namespace {

struct Failure {
    std::string message;
};

[[noreturn]] void fail(const std::string &m) { throw Failure{m}; }

std::string quoted_name(const std::string &n) { return n.empty() ? std::string() : " ('" + n + "')"; }

std::string mesh_label(const Model &m, int mesh, int prim)
{
    return "mesh " + std::to_string(mesh) + quoted_name(m.meshes[mesh].name) + " primitive " +
           std::to_string(prim);
}

double read_component(const unsigned char *p, int type, bool normalized)
{
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
        int8_t v;
        memcpy(&v, p, 1);
        return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v;
        memcpy(&v, p, 2);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v;
        memcpy(&v, p, 2);
        return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t v;
        memcpy(&v, p, 4);
        return normalized ? v / 4294967295.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float v;
        memcpy(&v, p, 4);
        return v;
    }
    default:
        return 0;
    }
}

int component_size(int type)
{
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
    }
}

// The bytes of `count` elements of `elem` bytes every `stride` bytes from byte
// `offset` of buffer view `view`, checked against the view and its buffer.
const unsigned char *view_range(const Model &m, int view, size_t offset, size_t stride, size_t count,
                                size_t elem, const std::string &what)
{
    if (view < 0 || (size_t)view >= m.bufferViews.size())
        fail(what + ": buffer view " + std::to_string(view) + " does not exist");
    const tinygltf::BufferView &bv = m.bufferViews[view];
    if (bv.buffer < 0 || (size_t)bv.buffer >= m.buffers.size())
        fail("buffer view " + std::to_string(view) + ": buffer " + std::to_string(bv.buffer) +
             " does not exist");
    const tinygltf::Buffer &buf = m.buffers[bv.buffer];
    if (buf.data.size() < bv.byteOffset + bv.byteLength)
        fail("buffer " + std::to_string(bv.buffer) + quoted_name(buf.name) + " is missing or shorter (" +
             std::to_string(buf.data.size()) + " bytes) than buffer view " + std::to_string(view) +
             " needs (" + std::to_string(bv.byteOffset + bv.byteLength) + " bytes)" +
             (buf.uri.empty() ? std::string() : "; uri '" + buf.uri.substr(0, 200) + "'"));
    if (count > 0 && (offset > bv.byteLength || stride * (count - 1) + elem > bv.byteLength - offset))
        fail(what + ": runs past the end of buffer view " + std::to_string(view));
    return buf.data.data() + bv.byteOffset + offset;
}

// Reads accessor `index` as doubles (count * components), normalized integers
// mapped as the spec says, sparse substitution applied; `want` components per
// element unless 0, and `count` elements (else fail(*mismatch)) unless mismatch is
// null. Everything is checked before the values are allocated, so a
// small file cannot make the reader allocate much: elements read from a buffer
// view exist in the file (view_range), and an accessor without one (zeros, its
// sparse values aside) may hold at most as many values as CLI_MAX_VERTICES
// elements of 4 components (a morph target's displacements, a skin's weights).
std::vector<double> read_accessor_want(const Model &m, int index, int want, int &components, const std::string &role,
                                       size_t count = 0, const std::string *mismatch = nullptr)
{
    std::string what = role + ": accessor " + std::to_string(index);
    if (index < 0 || (size_t)index >= m.accessors.size()) fail(what + " does not exist");
    const tinygltf::Accessor &a = m.accessors[index];
    components = tinygltf::GetNumComponentsInType(a.type);
    int csize = component_size(a.componentType);
    if (components <= 0 || csize == 0) fail(what + ": unknown type or component type");
    if (want > 0 && components != want)
        fail(what + " has " + std::to_string(components) + " components per element, expected " +
             std::to_string(want));
    if (mismatch && a.count != count) fail(*mismatch);
    size_t elem = (size_t)components * csize;
    if (a.count > (size_t)1 << 28) fail(what + ": too many elements");
    const unsigned char *p = nullptr;
    size_t stride = elem;
    if (a.bufferView >= 0) {
        int bs = m.bufferViews.size() > (size_t)a.bufferView ? m.bufferViews[a.bufferView].byteStride : 0;
        if (bs > 0) stride = (size_t)bs;
        p = view_range(m, a.bufferView, a.byteOffset, stride, a.count, elem, what);
    } else if ((uint64_t)a.count * (uint64_t)components > 4 * (uint64_t)CLI_MAX_VERTICES) {
        fail(what + ": " + std::to_string(a.count) + " elements of " + std::to_string(components) +
             " components without a buffer view (more values than " + std::to_string(CLI_MAX_VERTICES) +
             " elements of 4)");
    }
    const unsigned char *ip = nullptr, *vp = nullptr;
    size_t n = 0;
    int isize = 0;
    if (a.sparse.isSparse) {
        n = (size_t)a.sparse.count;
        isize = component_size(a.sparse.indices.componentType);
        if (a.sparse.count < 0 || n > a.count || isize == 0 ||
            a.sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
            a.sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT ||
            a.sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT)
            fail(what + ": bad sparse count or index type");
        ip = view_range(m, a.sparse.indices.bufferView, a.sparse.indices.byteOffset, isize, n, isize,
                        what + " sparse indices");
        vp = view_range(m, a.sparse.values.bufferView, a.sparse.values.byteOffset, elem, n, elem,
                        what + " sparse values");
    }
    std::vector<double> out((size_t)a.count * components, 0.0);
    if (p)
        for (size_t i = 0; i < a.count; i++)
            for (int c = 0; c < components; c++)
                out[i * components + c] = read_component(p + i * stride + (size_t)c * csize,
                                                          a.componentType, a.normalized);
    for (size_t i = 0; i < n; i++) {
        double di = read_component(ip + i * isize, a.sparse.indices.componentType, false);
        if (di >= (double)a.count) fail(what + ": sparse index " + std::to_string((long long)di) +
                                        " is out of range");
        size_t e = (size_t)di;
        for (int c = 0; c < components; c++)
            out[e * components + c] = read_component(vp + i * elem + (size_t)c * csize,
                                                      a.componentType, a.normalized);
    }
    return out;
}

std::vector<double> read_accessor(const Model &m, int index, int &components, const std::string &role)
{
    return read_accessor_want(m, index, 0, components, role);
}

std::vector<double> read_accessor_expect(const Model &m, int index, int want, const std::string &role)
{
    int comps = 0;
    return read_accessor_want(m, index, want, comps, role);
}

// A vertex attribute: `want` components for each of the primitive's vc vertices.
std::vector<double> read_attribute(const Model &m, int index, int want, size_t vc, const std::string &role,
                                   const std::string &mismatch)
{
    int comps = 0;
    return read_accessor_want(m, index, want, comps, role, vc, &mismatch);
}

bool is_integer_text(const char *s)
{
    if (!*s) return false;
    for (; *s; s++)
        if (*s < '0' || *s > '9') return false;
    return true;
}

// Keeps the encoded image bytes instead of decoding them (they travel in gMAT).
bool keep_image_bytes(tinygltf::Image *image, const int, std::string *, std::string *, int, int,
                      const unsigned char *bytes, int size, void *)
{
    image->image.assign(bytes, bytes + size);
    image->as_is = true;
    return true;
}

std::string sniff_mime(const std::vector<unsigned char> &b, const std::string &given)
{
    if (!given.empty()) return given;
    if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "image/png";
    if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8) return "image/jpeg";
    if (b.size() >= 12 && memcmp(b.data(), "RIFF", 4) == 0 && memcmp(b.data() + 8, "WEBP", 4) == 0)
        return "image/webp";
    return "application/octet-stream";
}

void load_model(gltf_scene *s, const char *path)
{
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(keep_image_bytes, nullptr);
    std::string err, warn;
    bool binary = false;
    FILE *f = fopen(path, "rb");
    if (!f) fail(std::string("cannot open: ") + strerror(errno));
    char magic[4] = {0, 0, 0, 0};
    size_t got = fread(magic, 1, 4, f);
    fclose(f);
    binary = got == 4 && memcmp(magic, "glTF", 4) == 0;
    bool ok = binary ? loader.LoadBinaryFromFile(&s->model, &err, &warn, path)
                     : loader.LoadASCIIFromFile(&s->model, &err, &warn, path);
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
        for (char &c : err)
            if (c == '\n') c = ';';
        fail("not a readable glTF 2.0 file: " + (err.empty() ? std::string("tinygltf refused it") : err));
    }
    // Compressed buffer views: readable only through their uncompressed fallback,
    // which exists when the extension is not required and the buffer has the data.
    const Model &m = s->model;
    for (const std::string &e : m.extensionsRequired) {
        if (e == "KHR_draco_mesh_compression") s->draco_required = true;
        if (e == "EXT_meshopt_compression" || e == "KHR_meshopt_compression") s->meshopt_required = true;
    }
    for (size_t i = 0; i < m.bufferViews.size(); i++) {
        const tinygltf::BufferView &bv = m.bufferViews[i];
        const char *ext = bv.extensions.count("EXT_meshopt_compression") ? "EXT_meshopt_compression"
                        : bv.extensions.count("KHR_meshopt_compression") ? "KHR_meshopt_compression" : nullptr;
        if (!ext) continue;
        bool fallback = bv.buffer >= 0 && (size_t)bv.buffer < m.buffers.size() &&
                        m.buffers[bv.buffer].data.size() >= bv.byteOffset + bv.byteLength;
        if (s->meshopt_required || !fallback)
            fail("buffer view " + std::to_string(i) + " is compressed with " + ext +
                 (fallback ? "" : " without uncompressed fallback data") +
                 ", which meshlift cannot read; decompress the file first (e.g. gltfpack -noq or "
                 "gltf-transform)");
    }
}

Interp parse_interp(const std::string &s, const std::string &where)
{
    if (s.empty() || s == "LINEAR") return INTERP_LINEAR;
    if (s == "STEP") return INTERP_STEP;
    if (s == "CUBICSPLINE") return INTERP_CUBIC;
    fail(where + ": unknown interpolation '" + s + "'");
}

size_t target_count_of(const Model &m, int node)
{
    int mesh = m.nodes[node].mesh;
    if (mesh < 0 || (size_t)mesh >= m.meshes.size()) return 0;
    size_t n = 0;
    for (const auto &p : m.meshes[mesh].primitives) n = std::max(n, p.targets.size());
    return n;
}

void load_animation(gltf_scene *s, const char *choice)
{
    const Model &m = s->model;
    if (m.animations.empty()) {
        if (choice) fail("--animation " + std::string(choice) + ": the file has no animations");
        return;
    }
    size_t index = 0;
    if (choice) {
        bool found = false;
        for (size_t i = 0; i < m.animations.size() && !found; i++)
            if (m.animations[i].name == choice) {
                index = i;
                found = true;
            }
        if (!found && is_integer_text(choice)) {
            unsigned long v = strtoul(choice, nullptr, 10);
            if (v < m.animations.size()) {
                index = v;
                found = true;
            }
        }
        if (!found) {
            std::string list;
            for (size_t i = 0; i < m.animations.size(); i++)
                list += (i ? ", " : "") + std::to_string(i) +
                        (m.animations[i].name.empty() ? "" : " '" + m.animations[i].name + "'");
            fail("--animation " + std::string(choice) + ": no such animation (the file has " + list + ")");
        }
    }
    const tinygltf::Animation &an = m.animations[index];
    s->animation_name = an.name;
    std::string aname = "animation " + std::to_string(index) + quoted_name(an.name);
    for (size_t ci = 0; ci < an.channels.size(); ci++) {
        const tinygltf::AnimationChannel &ch = an.channels[ci];
        std::string where = aname + " channel " + std::to_string(ci);
        if (ch.target_node < 0) continue;  // no target: ignored, as the spec allows
        if ((size_t)ch.target_node >= m.nodes.size()) fail(where + ": node " + std::to_string(ch.target_node) + " does not exist");
        if (ch.sampler < 0 || (size_t)ch.sampler >= an.samplers.size()) fail(where + ": sampler does not exist");
        Channel c;
        c.node = ch.target_node;
        if (ch.target_path == "translation") { c.path = PATH_T; c.width = 3; }
        else if (ch.target_path == "rotation") { c.path = PATH_R; c.width = 4; }
        else if (ch.target_path == "scale") { c.path = PATH_S; c.width = 3; }
        else if (ch.target_path == "weights") { c.path = PATH_W; c.width = (int)target_count_of(m, c.node); }
        else continue;  // "pointer" and extension paths do not move vertices we bake
        const tinygltf::AnimationSampler &sm = an.samplers[ch.sampler];
        c.interp = parse_interp(sm.interpolation, where);
        c.times = read_accessor_expect(m, sm.input, 1, where + " input");
        int comps = 0;
        c.values = read_accessor(m, sm.output, comps, where + " output");
        if (c.times.empty()) fail(where + ": the sampler has no keys");
        for (size_t i = 0; i < c.times.size(); i++)
            if (!std::isfinite(c.times[i]) || (i > 0 && c.times[i] < c.times[i - 1]))
                fail(where + ": key times must be finite and increasing");
        size_t per_key = (c.interp == INTERP_CUBIC ? 3 : 1);
        if (c.path == PATH_W) {
            if (c.width == 0) continue;  // weights of a node without morph targets move nothing
            if (comps != 1) fail(where + ": weights output must be scalars");
        } else if (comps != c.width) {
            fail(where + ": output has " + std::to_string(comps) + " components, " + ch.target_path +
                 " needs " + std::to_string(c.width));
        }
        if (c.values.size() != c.times.size() * per_key * (size_t)c.width)
            fail(where + ": output has " + std::to_string(c.values.size()) + " values for " +
                 std::to_string(c.times.size()) + " keys (expected " +
                 std::to_string(c.times.size() * per_key * (size_t)c.width) + ")");
        s->channels.push_back(std::move(c));
    }
}

// The sampling rate and the frame times: from the first to the last key of the
// animation, first and last included.
void plan_frames(gltf_scene *s, uint32_t fps_num, uint32_t fps_den)
{
    std::vector<double> times;
    for (const Channel &c : s->channels) times.insert(times.end(), c.times.begin(), c.times.end());
    std::sort(times.begin(), times.end());
    if (times.empty()) {
        s->t_start = s->t_end = 0;
    } else {
        s->t_start = times.front();
        s->t_end = times.back();
    }
    if (fps_num && fps_den) {
        s->fps_num = fps_num;
        s->fps_den = fps_den;
    } else {
        // Unique times (within a microsecond), the smallest step, and whether every
        // key lies on that step's grid.
        std::vector<double> u;
        for (double t : times)
            if (u.empty() || t - u.back() > 1e-6) u.push_back(t);
        bool regular = u.size() >= 2;
        double dt = 0;
        if (regular) {
            dt = u[1] - u[0];
            for (size_t i = 2; i < u.size(); i++) dt = std::min(dt, u[i] - u[i - 1]);
            for (double t : u) {
                double r = (t - u[0]) / dt;
                if (std::fabs(r - std::floor(r + 0.5)) > 0.01) regular = false;
            }
            if (1.0 / dt > 10000 || 1.0 / dt < 1e-3) regular = false;
        }
        s->fps_num = 30;
        s->fps_den = 1;
        if (regular) {
            double fps = 1.0 / dt;
            double r = std::floor(fps + 0.5);
            if (std::fabs(fps - r) < 1e-3 * fps && r >= 1) {
                s->fps_num = (uint32_t)r;
                s->fps_den = 1;
            } else {
                uint32_t num = (uint32_t)std::floor(fps * 1000 + 0.5), den = 1000;
                uint32_t a = num, b = den;
                while (b) { uint32_t t = a % b; a = b; b = t; }
                if (num > 0) {
                    s->fps_num = num / a;
                    s->fps_den = den / a;
                }
            }
        }
    }
    double duration = s->t_end - s->t_start;
    double steps = duration * s->fps_num / s->fps_den;
    if (steps > 1e7) fail("the animation lasts " + std::to_string(duration) + " s: too many frames at this rate");
    s->frames = duration > 0 ? (uint32_t)std::ceil(steps - 1e-3) + 1 : 1;
}

void collect_parts(gltf_scene *s, int scene_index, bool keep_normals)
{
    const Model &m = s->model;
    std::vector<int> roots;
    if (!m.scenes.empty()) {
        if (scene_index < 0) scene_index = m.defaultScene >= 0 ? m.defaultScene : 0;
        if ((size_t)scene_index >= m.scenes.size())
            fail("scene " + std::to_string(scene_index) + " does not exist (the file has " +
                 std::to_string(m.scenes.size()) + ")");
        roots = m.scenes[scene_index].nodes;
    } else {
        if (scene_index > 0) fail("scene " + std::to_string(scene_index) + " does not exist (the file has none)");
        std::vector<char> child(m.nodes.size(), 0);
        for (const auto &n : m.nodes)
            for (int c : n.children)
                if (c >= 0 && (size_t)c < m.nodes.size()) child[c] = 1;
        for (size_t i = 0; i < m.nodes.size(); i++)
            if (!child[i]) roots.push_back((int)i);
    }
    // Parents, checking the hierarchy is a forest.
    s->parent.assign(m.nodes.size(), -1);
    for (size_t i = 0; i < m.nodes.size(); i++)
        for (int c : m.nodes[i].children) {
            if (c < 0 || (size_t)c >= m.nodes.size())
                fail("node " + std::to_string(i) + ": child " + std::to_string(c) + " does not exist");
            if (s->parent[c] >= 0 || (size_t)c == i)
                fail("node " + std::to_string(c) + " has two parents or is its own child");
            s->parent[c] = (int)i;
        }
    // A cycle of single parents (A under B under A) is no forest either; joints may
    // lie outside the scene, so every node is checked, not only those reached.
    for (size_t i = 0; i < m.nodes.size(); i++) {
        size_t steps = 0;
        for (int p = s->parent[i]; p >= 0; p = s->parent[p])
            if (++steps > m.nodes.size()) fail("node " + std::to_string(i) + " is its own ancestor (a cycle)");
    }
    std::vector<int> order;
    std::vector<char> seen(m.nodes.size(), 0);
    std::vector<int> stack(roots.rbegin(), roots.rend());
    while (!stack.empty()) {
        int n = stack.back();
        stack.pop_back();
        if (n < 0 || (size_t)n >= m.nodes.size()) fail("scene: node " + std::to_string(n) + " does not exist");
        if (seen[n]) fail("node " + std::to_string(n) + " is reached twice from the scene (a cycle)");
        seen[n] = 1;
        order.push_back(n);
        const auto &ch = m.nodes[n].children;
        for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back(*it);
    }
    uint64_t vertices = 0;
    for (int n : order) {
        const tinygltf::Node &node = m.nodes[n];
        if (node.mesh < 0) continue;
        if ((size_t)node.mesh >= m.meshes.size()) fail("node " + std::to_string(n) + ": mesh " + std::to_string(node.mesh) + " does not exist");
        if (node.skin >= 0 && (size_t)node.skin >= m.skins.size()) fail("node " + std::to_string(n) + ": skin " + std::to_string(node.skin) + " does not exist");
        const tinygltf::Mesh &mesh = m.meshes[node.mesh];
        for (size_t pi = 0; pi < mesh.primitives.size(); pi++) {
            const tinygltf::Primitive &pr = mesh.primitives[pi];
            std::string label = mesh_label(m, node.mesh, (int)pi);
            if (pr.extensions.count("KHR_draco_mesh_compression")) {
                // Usable only through uncompressed fallback accessors (extension not
                // required, POSITION backed by a buffer view).
                auto p = pr.attributes.find("POSITION");
                bool fallback = !s->draco_required && p != pr.attributes.end() && p->second >= 0 &&
                                (size_t)p->second < m.accessors.size() && m.accessors[p->second].bufferView >= 0;
                if (!fallback)
                    fail(label + " is compressed with KHR_draco_mesh_compression, which meshlift cannot "
                         "read; decompress the file first (e.g. gltf-transform)");
            }
            static const char *const mode_names[] = {"POINTS", "LINES", "LINE_LOOP", "LINE_STRIP"};
            if (pr.mode >= 0 && pr.mode <= 3)
                fail(label + " has mode " + mode_names[pr.mode] + "; meshlift takes triangle "
                     "primitives only (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN)");
            if (pr.mode > 6) fail(label + ": unknown mode " + std::to_string(pr.mode));
            auto pos_it = pr.attributes.find("POSITION");
            if (pos_it == pr.attributes.end()) fail(label + " has no POSITION attribute");
            PartData d;
            d.info.node = (uint32_t)n;
            d.info.mesh = (uint32_t)node.mesh;
            d.info.primitive = (uint32_t)pi;
            d.info.mode = pr.mode < 0 ? 4 : (uint32_t)pr.mode;
            d.info.node_name = node.name;
            d.info.mesh_name = mesh.name;
            d.info.material = pr.material;
            if (pr.material >= 0 && (size_t)pr.material < m.materials.size())
                d.info.material_name = m.materials[pr.material].name;
            else
                d.info.material = -1;
            d.skin = node.skin;
            d.pos = read_accessor_expect(m, pos_it->second, 3, label + " POSITION");
            size_t vc = d.pos.size() / 3;
            if (vc == 0) fail(label + " has no vertices");
            auto uv_it = pr.attributes.find("TEXCOORD_0");
            if (uv_it != pr.attributes.end()) {
                d.uv = read_attribute(m, uv_it->second, 2, vc, label + " TEXCOORD_0",
                                      label + ": TEXCOORD_0 and POSITION have different counts");
            }
            if (keep_normals) {
                auto n_it = pr.attributes.find("NORMAL");
                if (n_it != pr.attributes.end()) {
                    d.nrm = read_attribute(m, n_it->second, 3, vc, label + " NORMAL",
                                           label + ": NORMAL and POSITION have different counts");
                }
            }
            for (size_t ti = 0; ti < pr.targets.size(); ti++) {
                const auto &tg = pr.targets[ti];
                std::string tl = label + " target " + std::to_string(ti);
                auto tp = tg.find("POSITION");
                d.targets.emplace_back();
                if (tp != tg.end()) {
                    d.targets.back() = read_attribute(m, tp->second, 3, vc, tl + " POSITION",
                                                      tl + ": POSITION count differs from the primitive's");
                }
                d.ntargets.emplace_back();
                auto tn = tg.find("NORMAL");
                if (!d.nrm.empty() && tn != tg.end()) {
                    d.ntargets.back() = read_attribute(m, tn->second, 3, vc, tl + " NORMAL",
                                                       tl + ": NORMAL count differs from the primitive's");
                }
            }
            if (d.skin >= 0) {
                const tinygltf::Skin &skin = m.skins[d.skin];
                for (int set = 0; set < 4; set++) {
                    auto j = pr.attributes.find("JOINTS_" + std::to_string(set));
                    auto w = pr.attributes.find("WEIGHTS_" + std::to_string(set));
                    if (j == pr.attributes.end() && w == pr.attributes.end()) break;
                    if (j == pr.attributes.end() || w == pr.attributes.end())
                        fail(label + ": JOINTS_" + std::to_string(set) + " and WEIGHTS_" + std::to_string(set) + " must come together");
                    const std::string counts = label + ": JOINTS_/WEIGHTS_" + std::to_string(set) + " count differs from POSITION's";
                    std::vector<double> jv = read_attribute(m, j->second, 4, vc, label + " JOINTS_" + std::to_string(set), counts);
                    std::vector<double> wv = read_attribute(m, w->second, 4, vc, label + " WEIGHTS_" + std::to_string(set), counts);
                    // the types glTF 2.0 allows (3.7.3.1): joints are indices, so
                    // each value is a small whole number below
                    const tinygltf::Accessor &ja = m.accessors[j->second], &wa = m.accessors[w->second];
                    if (ja.normalized || (ja.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                                          ja.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT))
                        fail(label + ": JOINTS_" + std::to_string(set) + " must be unsigned byte or short");
                    if (wa.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT &&
                        !(wa.normalized && (wa.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                            wa.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)))
                        fail(label + ": WEIGHTS_" + std::to_string(set) + " must be float or normalized unsigned byte or short");
                    d.influences += 4;
                    d.joints.resize((size_t)d.influences * vc);
                    d.weights.resize((size_t)d.influences * vc);
                    // Re-layout: per vertex, all influences together.
                    std::vector<int> nj((size_t)d.influences * vc);
                    std::vector<double> nw((size_t)d.influences * vc);
                    int old = d.influences - 4;
                    for (size_t v = 0; v < vc; v++) {
                        for (int k = 0; k < old; k++) {
                            nj[v * d.influences + k] = d.joints[v * old + k];
                            nw[v * d.influences + k] = d.weights[v * old + k];
                        }
                        for (int k = 0; k < 4; k++) {
                            double jd = jv[v * 4 + k];
                            double wd = wv[v * 4 + k];
                            if (wd != 0 && (jd < 0 || jd >= (double)skin.joints.size()))
                                fail(label + ": vertex " + std::to_string(v) + " names joint " +
                                     std::to_string((long long)jd) + " of skin " + std::to_string(d.skin) +
                                     ", which has " + std::to_string(skin.joints.size()));
                            nj[v * d.influences + old + k] = wd != 0 ? (int)jd : 0;
                            nw[v * d.influences + old + k] = wd;
                        }
                    }
                    d.joints.swap(nj);
                    d.weights.swap(nw);
                }
                if (d.influences == 0) fail(label + ": the node has a skin but the primitive has no JOINTS_0/WEIGHTS_0");
                // Normalised weights; a vertex whose weights sum to zero keeps the
                // mesh node's transform (as if unskinned).
                for (size_t v = 0; v < vc; v++) {
                    double sum = 0;
                    for (int k = 0; k < d.influences; k++) sum += d.weights[v * d.influences + k];
                    for (int k = 0; k < d.influences; k++)
                        d.weights[v * d.influences + k] = sum > 0 ? d.weights[v * d.influences + k] / sum : 0;
                }
            }
            // Triangles in the part's numbering.
            std::vector<uint32_t> idx;
            if (pr.indices >= 0) {
                int comps = 0;
                std::vector<double> iv = read_accessor(m, pr.indices, comps, label + " indices");
                const tinygltf::Accessor &ia = m.accessors[pr.indices];
                if (comps != 1 || ia.normalized ||
                    (ia.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                     ia.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                     ia.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
                    fail(label + ": indices must be unsigned byte, short or int scalars");
                idx.resize(iv.size());
                for (size_t i = 0; i < iv.size(); i++) {
                    if (iv[i] >= (double)vc)
                        fail(label + ": index " + std::to_string((unsigned long long)iv[i]) + " at position " +
                             std::to_string(i) + " is out of range (the primitive has " + std::to_string(vc) + " vertices)");
                    idx[i] = (uint32_t)iv[i];
                }
            } else {
                idx.resize(vc);
                for (size_t i = 0; i < vc; i++) idx[i] = (uint32_t)i;
            }
            std::vector<uint32_t> tri;
            if (d.info.mode == 4) {
                if (idx.size() % 3 != 0)
                    fail(label + ": " + std::to_string(idx.size()) + " indices is not a whole number of triangles");
                tri = idx;
            } else {
                // Strips and fans (spec 3.7.2.1); their degenerate triangles are dropped.
                for (size_t i = 0; i + 2 < idx.size(); i++) {
                    uint32_t a, b, c;
                    if (d.info.mode == 5) {
                        a = idx[i];
                        b = idx[i + 1 + i % 2];
                        c = idx[i + 2 - i % 2];
                    } else {
                        a = idx[i + 1];
                        b = idx[i + 2];
                        c = idx[0];
                    }
                    if (a == b || b == c || a == c) continue;
                    tri.push_back(a);
                    tri.push_back(b);
                    tri.push_back(c);
                }
            }
            d.info.first_vertex = (uint32_t)vertices;
            d.info.vertex_count = (uint32_t)vc;
            d.info.first_index = (uint32_t)s->triangles.size();
            d.info.index_count = (uint32_t)tri.size();
            for (uint32_t t : tri) s->triangles.push_back(t + (uint32_t)vertices);
            vertices += vc;
            if (vertices > CLI_MAX_VERTICES || s->triangles.size() / 3 > CLI_MAX_TRIANGLES)
                fail("the scene has more vertices or triangles than meshlift takes");
            s->parts.push_back(std::move(d));
        }
    }
    if (s->parts.empty()) fail("the scene has no triangle mesh");
    s->vertex_count = (uint32_t)vertices;
    // Skins: joints and inverse bind matrices are checked once here.
    for (size_t k = 0; k < m.skins.size(); k++) {
        for (int j : m.skins[k].joints)
            if (j < 0 || (size_t)j >= m.nodes.size())
                fail("skin " + std::to_string(k) + ": joint node " + std::to_string(j) + " does not exist");
        s->ibm.emplace_back();
        if (m.skins[k].inverseBindMatrices >= 0) {
            s->ibm.back() = read_accessor_expect(m, m.skins[k].inverseBindMatrices, 16,
                                                 "skin " + std::to_string(k) + " inverseBindMatrices");
            if (s->ibm.back().size() < 16 * m.skins[k].joints.size())
                fail("skin " + std::to_string(k) + ": fewer inverse bind matrices than joints");
        }
    }
}

void normalize4(double *q)
{
    double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (n > 0)
        for (int i = 0; i < 4; i++) q[i] /= n;
}

void sample(const Channel &c, double t, double *out)
{
    const size_t n = c.times.size();
    const int w = c.width;
    const size_t per_key = c.interp == INTERP_CUBIC ? 3 : 1;
    const size_t vpart = c.interp == INTERP_CUBIC ? 1 : 0;
    auto val = [&](size_t key, size_t part) { return &c.values[(key * per_key + part) * w]; };
    // Sampling times are computed in double, keys are floats: a time within this
    // tolerance of a key counts as the key (what matters for STEP).
    const double eps = 1e-6 * std::max(1.0, std::fabs(t));
    size_t i;
    if (n == 1 || t <= c.times[0] + eps) {
        i = 0;
    } else if (t >= c.times[n - 1] - eps) {
        i = n - 1;
    } else {
        i = (size_t)(std::upper_bound(c.times.begin(), c.times.end(), t + eps) - c.times.begin()) - 1;
        double t0 = c.times[i], t1 = c.times[i + 1], td = t1 - t0;
        if (c.interp != INTERP_STEP && td > 0) {
            double s = std::min(1.0, std::max(0.0, (t - t0) / td));
            const double *a = val(i, vpart), *b = val(i + 1, vpart);
            if (c.interp == INTERP_LINEAR) {
                if (c.path == PATH_R) {
                    double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
                    double sign = d < 0 ? -1.0 : 1.0;
                    d = std::fabs(d);
                    double wa, wb;
                    if (d > 0.9999995) {
                        wa = 1 - s;
                        wb = s;
                    } else {
                        double th = std::acos(std::min(1.0, d)), st = std::sin(th);
                        wa = std::sin((1 - s) * th) / st;
                        wb = std::sin(s * th) / st;
                    }
                    for (int k = 0; k < 4; k++) out[k] = wa * a[k] + sign * wb * b[k];
                    normalize4(out);
                } else {
                    for (int k = 0; k < w; k++) out[k] = a[k] + s * (b[k] - a[k]);
                }
            } else {
                const double *bo = val(i, 2), *ai = val(i + 1, 0);
                double s2 = s * s, s3 = s2 * s;
                double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
                for (int k = 0; k < w; k++) out[k] = h00 * a[k] + h10 * td * bo[k] + h01 * b[k] + h11 * td * ai[k];
                if (c.path == PATH_R) normalize4(out);
            }
            return;
        }
    }
    const double *v = val(i, vpart);
    for (int k = 0; k < w; k++) out[k] = v[k];
    if (c.path == PATH_R) normalize4(out);
}

Mat4 local_of(const gltf_scene *s, int n)
{
    const tinygltf::Node &node = s->model.nodes[n];
    Mat4 local;
    if (node.matrix.size() == 16) {
        for (int i = 0; i < 16; i++) local.m[i] = node.matrix[i];
    } else {
        const NodeState &st = s->state[n];
        local = trs(st.t, st.r, st.s);
    }
    return local;
}

// The node's global matrix, computed once per frame: up the (acyclic, checked)
// chain of parents to the first known one, then down, without recursion.
const Mat4 &global_of(gltf_scene *s, int n)
{
    if (s->global_done[n]) return s->global[n];
    std::vector<int> chain;
    for (int p = n; p >= 0 && !s->global_done[p]; p = s->parent[p]) chain.push_back(p);
    for (size_t k = chain.size(); k-- > 0;) {
        int c = chain[k], p = s->parent[c];
        s->global[c] = p >= 0 ? mul(s->global[p], local_of(s, c)) : local_of(s, c);
        s->global_done[c] = 1;
    }
    return s->global[n];
}

void set_state(gltf_scene *s, double t)
{
    const Model &m = s->model;
    s->state.resize(m.nodes.size());
    for (size_t i = 0; i < m.nodes.size(); i++) {
        const tinygltf::Node &n = m.nodes[i];
        NodeState &st = s->state[i];
        for (int k = 0; k < 3; k++) {
            st.t[k] = n.translation.size() == 3 ? n.translation[k] : 0.0;
            st.s[k] = n.scale.size() == 3 ? n.scale[k] : 1.0;
        }
        for (int k = 0; k < 4; k++) st.r[k] = n.rotation.size() == 4 ? n.rotation[k] : (k == 3 ? 1.0 : 0.0);
        size_t tc = target_count_of(m, (int)i);
        st.w.assign(tc, 0.0);
        if (!n.weights.empty()) {
            for (size_t k = 0; k < tc && k < n.weights.size(); k++) st.w[k] = n.weights[k];
        } else if (n.mesh >= 0) {
            const auto &mw = m.meshes[n.mesh].weights;
            for (size_t k = 0; k < tc && k < mw.size(); k++) st.w[k] = mw[k];
        }
    }
    double buf[64];
    std::vector<double> wbuf;
    for (const Channel &c : s->channels) {
        NodeState &st = s->state[c.node];
        double *out = buf;
        if (c.width > 64) {
            wbuf.resize(c.width);
            out = wbuf.data();
        }
        sample(c, t, out);
        switch (c.path) {
        case PATH_T: std::copy(out, out + 3, st.t); break;
        case PATH_R: std::copy(out, out + 4, st.r); break;
        case PATH_S: std::copy(out, out + 3, st.s); break;
        case PATH_W: std::copy(out, out + std::min<size_t>(c.width, st.w.size()), st.w.begin()); break;
        }
    }
    s->global.resize(m.nodes.size());
    s->global_done.assign(m.nodes.size(), 0);
}

// 3x3 inverse transpose of a matrix's linear part (for normals), row-major out.
void normal_matrix(const Mat4 &a, double n[9])
{
    double m00 = a.at(0, 0), m01 = a.at(0, 1), m02 = a.at(0, 2);
    double m10 = a.at(1, 0), m11 = a.at(1, 1), m12 = a.at(1, 2);
    double m20 = a.at(2, 0), m21 = a.at(2, 1), m22 = a.at(2, 2);
    // cofactor matrix = det * inverse transpose; the scale does not matter for normals
    n[0] = m11 * m22 - m12 * m21; n[1] = m12 * m20 - m10 * m22; n[2] = m10 * m21 - m11 * m20;
    n[3] = m02 * m21 - m01 * m22; n[4] = m00 * m22 - m02 * m20; n[5] = m01 * m20 - m00 * m21;
    n[6] = m01 * m12 - m02 * m11; n[7] = m02 * m10 - m00 * m12; n[8] = m00 * m11 - m01 * m10;
}

// Evaluates every vertex at time t; normals (3 per vertex) too when nrm_out.
void evaluate(gltf_scene *s, double t, float *xyz, std::vector<float> *nrm_out)
{
    set_state(s, t);
    const Model &m = s->model;
    std::vector<Mat4> joint_mats;
    for (const PartData &d : s->parts) {
        const NodeState &st = s->state[d.info.node];
        size_t vc = d.info.vertex_count;
        const Mat4 &node_global = global_of(s, (int)d.info.node);
        if (d.skin >= 0) {
            const tinygltf::Skin &skin = m.skins[d.skin];
            joint_mats.resize(skin.joints.size());
            const std::vector<double> &ibm = s->ibm[d.skin];
            for (size_t j = 0; j < skin.joints.size(); j++) {
                Mat4 ib = Mat4::identity();
                if (!ibm.empty()) std::copy(&ibm[16 * j], &ibm[16 * j] + 16, ib.m);
                joint_mats[j] = mul(global_of(s, skin.joints[j]), ib);
            }
        }
        for (size_t v = 0; v < vc; v++) {
            double p[3] = {d.pos[3 * v], d.pos[3 * v + 1], d.pos[3 * v + 2]};
            double nn[3] = {0, 0, 0};
            bool want_n = nrm_out && !d.nrm.empty();
            if (want_n) for (int k = 0; k < 3; k++) nn[k] = d.nrm[3 * v + k];
            for (size_t ti = 0; ti < d.targets.size() && ti < st.w.size(); ti++) {
                double w = st.w[ti];
                if (w == 0) continue;
                if (!d.targets[ti].empty())
                    for (int k = 0; k < 3; k++) p[k] += w * d.targets[ti][3 * v + k];
                if (want_n && !d.ntargets[ti].empty())
                    for (int k = 0; k < 3; k++) nn[k] += w * d.ntargets[ti][3 * v + k];
            }
            Mat4 mtx;
            const Mat4 *use = &node_global;
            if (d.skin >= 0) {
                double sum = 0;
                for (int k = 0; k < d.influences; k++) sum += d.weights[v * d.influences + k];
                if (sum > 0) {
                    for (int i = 0; i < 16; i++) mtx.m[i] = 0;
                    for (int k = 0; k < d.influences; k++) {
                        double w = d.weights[v * d.influences + k];
                        if (w == 0) continue;
                        const Mat4 &jm = joint_mats[d.joints[v * d.influences + k]];
                        for (int i = 0; i < 16; i++) mtx.m[i] += w * jm.m[i];
                    }
                    use = &mtx;
                }
            }
            float *o = xyz + 3 * (d.info.first_vertex + v);
            for (int r = 0; r < 3; r++)
                o[r] = (float)(use->at(r, 0) * p[0] + use->at(r, 1) * p[1] + use->at(r, 2) * p[2] + use->at(r, 3));
            if (want_n) {
                double nm[9], q[3];
                normal_matrix(*use, nm);
                for (int r = 0; r < 3; r++) q[r] = nm[3 * r] * nn[0] + nm[3 * r + 1] * nn[1] + nm[3 * r + 2] * nn[2];
                double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
                float *no = nrm_out->data() + 3 * (d.info.first_vertex + v);
                for (int r = 0; r < 3; r++) no[r] = (float)(len > 0 ? q[r] / len : 0.0);
            }
        }
    }
}

void make_chunks(gltf_scene *s, bool keep_normals)
{
    const Model &m = s->model;
    std::vector<Part> parts;
    gltf_chunks::Attributes at;
    at.vertex_count = s->vertex_count;
    for (const PartData &d : s->parts) {
        parts.push_back(d.info);
        uint8_t f = 0;
        if (!d.uv.empty()) { f |= gltf_chunks::PART_UV; at.has_uv = true; }
        if (!d.nrm.empty()) { f |= gltf_chunks::PART_NORMAL; at.has_normals = true; }
        at.part_flags.push_back(f);
    }
    if (at.has_uv) {
        at.uv.assign(2 * (size_t)s->vertex_count, 0.0f);
        for (const PartData &d : s->parts)
            for (size_t i = 0; i < d.uv.size(); i++) at.uv[2 * (size_t)d.info.first_vertex + i] = (float)d.uv[i];
    }
    if (keep_normals && at.has_normals) {
        std::vector<float> xyz(3 * (size_t)s->vertex_count);
        at.normals.assign(3 * (size_t)s->vertex_count, 0.0f);
        evaluate(s, s->t_start, xyz.data(), &at.normals);
    }
    // Materials (all of the file's, so part indices stay as they are) and the base
    // colour images they use.
    std::vector<gltf_chunks::Material> mats;
    std::vector<gltf_chunks::Image> images;
    std::map<int, int> image_of_source;
    for (const tinygltf::Material &src : m.materials) {
        gltf_chunks::Material d;
        d.name = src.name;
        const auto &pbr = src.pbrMetallicRoughness;
        for (int k = 0; k < 4 && k < (int)pbr.baseColorFactor.size(); k++) d.base_color[k] = (float)pbr.baseColorFactor[k];
        d.metallic = (float)pbr.metallicFactor;
        d.roughness = (float)pbr.roughnessFactor;
        for (int k = 0; k < 3 && k < (int)src.emissiveFactor.size(); k++) d.emissive[k] = (float)src.emissiveFactor[k];
        d.alpha_mode = src.alphaMode == "MASK" ? 1 : src.alphaMode == "BLEND" ? 2 : 0;
        d.alpha_cutoff = (float)src.alphaCutoff;
        d.double_sided = src.doubleSided ? 1 : 0;
        int tex = pbr.baseColorTexture.index;
        if (tex >= 0 && (size_t)tex < m.textures.size() && pbr.baseColorTexture.texCoord == 0) {
            const tinygltf::Texture &tx = m.textures[tex];
            if (tx.source >= 0 && (size_t)tx.source < m.images.size() && !m.images[tx.source].image.empty()) {
                auto it = image_of_source.find(tx.source);
                if (it == image_of_source.end()) {
                    const tinygltf::Image &im = m.images[tx.source];
                    gltf_chunks::Image ci;
                    ci.bytes = im.image;
                    ci.mime = sniff_mime(ci.bytes, im.mimeType);
                    ci.name = im.name.empty() ? im.uri.substr(0, 200) : im.name;
                    it = image_of_source.emplace(tx.source, (int)images.size()).first;
                    images.push_back(std::move(ci));
                }
                d.image = it->second;
                if (tx.sampler >= 0 && (size_t)tx.sampler < m.samplers.size()) {
                    const tinygltf::Sampler &sp = m.samplers[tx.sampler];
                    d.mag_filter = sp.magFilter > 0 ? (uint32_t)sp.magFilter : 0;
                    d.min_filter = sp.minFilter > 0 ? (uint32_t)sp.minFilter : 0;
                    d.wrap_s = (uint32_t)sp.wrapS;
                    d.wrap_t = (uint32_t)sp.wrapT;
                }
            }
        }
        mats.push_back(std::move(d));
    }
    s->chunk_type = {GLTF_CHUNK_PARTS, GLTF_CHUNK_ATTRIBUTES, GLTF_CHUNK_MATERIALS};
    s->chunk_data.push_back(gltf_chunks::encode_parts(parts));
    s->chunk_data.push_back(gltf_chunks::encode_attributes(at));
    s->chunk_data.push_back(gltf_chunks::encode_materials(mats, images));
}

}  // namespace

extern "C" {

int gltf_is_gltf_path(const char *path)
{
    if (cli_has_extension(path, ".gltf") || cli_has_extension(path, ".glb")) return 1;
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    char magic[4];
    size_t got = fread(magic, 1, 4, f);
    fclose(f);
    return got == 4 && memcmp(magic, "glTF", 4) == 0;
}

int gltf_scene_open(const char *path, const gltf_import_options *options, gltf_scene **out,
                    char *err, size_t errlen)
{
    *out = nullptr;
    gltf_import_options defaults;
    memset(&defaults, 0, sizeof defaults);
    if (!options) options = &defaults;
    std::unique_ptr<gltf_scene> s;
    try {
        s.reset(new gltf_scene);
        s->name = cli_display_name(path);
        int scene_index = -1;
        if (options->scene) {
            if (!is_integer_text(options->scene) || strlen(options->scene) > 9)
                fail(std::string("--scene must be a scene index, not '") + options->scene + "'");
            scene_index = atoi(options->scene);
        }
        load_model(s.get(), path);
        collect_parts(s.get(), scene_index, options->keep_normals != 0);
        load_animation(s.get(), options->animation);
        plan_frames(s.get(), options->fps_num, options->fps_den);
        make_chunks(s.get(), options->keep_normals != 0);
    } catch (const Failure &f) {
        cli_set_error(err, errlen, "%s: %s", s ? s->name.c_str() : cli_display_name(path), f.message.c_str());
        return -1;
    } catch (const std::bad_alloc &) {
        cli_set_error(err, errlen, "%s: out of memory", cli_display_name(path));
        return -1;
    } catch (const std::exception &e) {
        cli_set_error(err, errlen, "%s: %s", cli_display_name(path), e.what());
        return -1;
    }
    *out = s.release();
    return 0;
}

uint32_t gltf_scene_vertex_count(const gltf_scene *s) { return s->vertex_count; }

const uint32_t *gltf_scene_triangles(const gltf_scene *s, uint32_t *count)
{
    *count = (uint32_t)(s->triangles.size() / 3);
    return s->triangles.empty() ? nullptr : s->triangles.data();
}

uint32_t gltf_scene_frame_count(const gltf_scene *s) { return s->frames; }

void gltf_scene_fps(const gltf_scene *s, uint32_t *num, uint32_t *den)
{
    *num = s->fps_num;
    *den = s->fps_den;
}

double gltf_scene_frame_time(const gltf_scene *s, uint32_t k)
{
    if (k + 1 >= s->frames) return s->frames > 1 ? s->t_end : s->t_start;
    double t = s->t_start + (double)k * s->fps_den / s->fps_num;
    return std::min(t, s->t_end);
}

int gltf_scene_eval(gltf_scene *s, double t, float *xyz, char *err, size_t errlen)
{
    try {
        evaluate(s, t, xyz, nullptr);
    } catch (const Failure &f) {
        cli_set_error(err, errlen, "%s: %s", s->name.c_str(), f.message.c_str());
        return -1;
    } catch (const std::exception &e) {
        cli_set_error(err, errlen, "%s: %s", s->name.c_str(), e.what());
        return -1;
    }
    for (size_t i = 0; i < 3 * (size_t)s->vertex_count; i++)
        if (!std::isfinite(xyz[i])) {
            cli_set_error(err, errlen, "%s: at time %g s vertex %lu has a coordinate that is not finite",
                          s->name.c_str(), t, (unsigned long)(i / 3));
            return -1;
        }
    return 0;
}

int gltf_scene_frame(gltf_scene *s, uint32_t k, float *xyz, char *err, size_t errlen)
{
    return gltf_scene_eval(s, gltf_scene_frame_time(s, k), xyz, err, errlen);
}

size_t gltf_scene_chunk_count(const gltf_scene *s) { return s->chunk_data.size(); }

void gltf_scene_chunk(const gltf_scene *s, size_t index, char type[4], const void **data, size_t *size)
{
    memcpy(type, s->chunk_type[index].data(), 4);
    *data = s->chunk_data[index].data();
    *size = s->chunk_data[index].size();
}

const char *gltf_scene_animation_name(const gltf_scene *s) { return s->animation_name.c_str(); }
uint32_t gltf_scene_part_count(const gltf_scene *s) { return (uint32_t)s->parts.size(); }

void gltf_scene_close(gltf_scene *s) { delete s; }

}  // extern "C"
