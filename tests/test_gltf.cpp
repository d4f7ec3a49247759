// glTF import/export of the meshlift command (cli/gltf_*.cpp).
//
// The test writes its own asset: a matrix root node over a skinned and morphed
// mesh of two primitives (TRIANGLES with indices, a TRIANGLE_STRIP), JOINTS/WEIGHTS
// _0 and _1 with normalized integer weights that do not sum to one, a sparse morph
// target, a CUBICSPLINE rotation with unequal key intervals, a matrix joint, a
// morph mesh with default weights and an interleaved POSITION, LINEAR slerp along
// the shorter arc, STEP translation, and animated normalized-byte weights. Baked
// positions are checked against closed forms written here (angles from the
// Hermite curve of the quaternion's z and w, explicit rotations), not the
// importer's matrices. Then: lossless encode -> decode is exact on the grid, the
// exported .glb loads in tinygltf and its base + morph target k is frame k, it
// re-imports to the same positions, and unsupported inputs give clear errors.
extern "C" {
#include "cli_common.h"
#include "commands.h"
#include "mlf_source.h"
#include "testutil.h"
}
#include "gltf_chunks.h"
#include "gltf_io.h"

#include <tiny_gltf.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

const double PI = 3.14159265358979323846;

// ------------------------------------------------------------ asset writer

struct Asset {
    std::vector<unsigned char> bin;
    std::vector<std::string> views, accessors;

    int target = 0;  // the target of the next views (34962 vertex data, 34963 indices, 0 none)

    int view(const void *data, size_t size, int stride = 0)
    {
        while (bin.size() % 4) bin.push_back(0);
        std::ostringstream o;
        o << "{\"buffer\":0,\"byteOffset\":" << bin.size() << ",\"byteLength\":" << size;
        if (stride) o << ",\"byteStride\":" << stride;
        if (target) o << ",\"target\":" << target;
        o << "}";
        const unsigned char *p = (const unsigned char *)data;
        bin.insert(bin.end(), p, p + size);
        views.push_back(o.str());
        return (int)views.size() - 1;
    }
    int accessor(const std::string &json)
    {
        accessors.push_back(json);
        return (int)accessors.size() - 1;
    }
    // A tightly packed accessor of its own view.
    template <class T>
    int packed(const std::vector<T> &v, int ctype, int count, const char *type, bool normalized = false,
               const std::string &extra = "")
    {
        int bv = view(v.data(), v.size() * sizeof(T));
        std::ostringstream o;
        o << "{\"bufferView\":" << bv << ",\"componentType\":" << ctype << ",\"count\":" << count
          << ",\"type\":\"" << type << "\"" << (normalized ? ",\"normalized\":true" : "") << extra << "}";
        return accessor(o.str());
    }
};

std::string join(const std::vector<std::string> &v)
{
    std::string s;
    for (size_t i = 0; i < v.size(); i++) s += (i ? "," : "") + v[i];
    return s;
}

std::string minmax3(const std::vector<float> &p)
{
    float lo[3] = {p[0], p[1], p[2]}, hi[3] = {p[0], p[1], p[2]};
    for (size_t i = 0; i < p.size(); i++) {
        lo[i % 3] = std::min(lo[i % 3], p[i]);
        hi[i % 3] = std::max(hi[i % 3], p[i]);
    }
    std::ostringstream o;
    o << ",\"min\":[" << lo[0] << "," << lo[1] << "," << lo[2] << "],\"max\":[" << hi[0] << "," << hi[1] << "," << hi[2] << "]";
    return o.str();
}

// Keyframe data of the rotation CUBICSPLINE (node 1): times, angles about +Z and
// the (z, w) components of the in- and out-tangents.
const float ROT_T[3] = {0.0f, 0.5f, 2.0f};
const double ROT_A[3] = {0.0, 60.0, 150.0};
const float ROT_IN[3][2] = {{0, 0}, {0.3f, -0.2f}, {0.1f, -0.3f}};
const float ROT_OUT[3][2] = {{0.4f, -0.1f}, {0.2f, -0.15f}, {0, 0}};

struct Files {
    std::string dir, gltf, bin, json;
};

// Builds the asset; returns its JSON (buffer uri "asset.bin") and fills bin.
std::string build_asset(Asset &a)
{
    const int F = 5126, UB = 5121, US = 5123;
    a.target = 34962;
    // Mesh 0, primitive 0: quad, indices, two targets (0 sparse), JOINTS/WEIGHTS _0 and _1.
    std::vector<float> p0 = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    int pos0 = a.packed(p0, F, 4, "VEC3", false, minmax3(p0));
    std::vector<uint8_t> idx0 = {0, 1, 2, 0, 2, 3};
    a.target = 34963;
    int ind0 = a.packed(idx0, UB, 6, "SCALAR");
    a.target = 0;  // the sparse target's views
    std::vector<uint8_t> sp_idx = {2};
    std::vector<float> sp_val = {0, 0, 1};
    int sv_i = a.view(sp_idx.data(), 1), sv_v = a.view(sp_val.data(), 12);
    a.target = 34962;
    std::ostringstream sp;
    sp << "{\"componentType\":" << F << ",\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[0,0,1],"
       << "\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":" << sv_i << ",\"componentType\":" << UB
       << "},\"values\":{\"bufferView\":" << sv_v << "}}}";
    int t00 = a.accessor(sp.str());
    std::vector<float> d1 = {0, 0, 0, 0, 0, 0.1f, 0, 0, 0.2f, 0, 0, 0.3f};
    int t01 = a.packed(d1, F, 4, "VEC3", false, minmax3(d1));
    // vertex 3's weights sum to 64/255 + 0.5 on purpose (the importer normalises);
    // the rest is valid glTF (Khronos glTF-Validator: that sum is its only error)
    std::vector<uint8_t> j0 = {0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0};
    std::vector<uint8_t> w0 = {255, 0, 0, 0, 128, 127, 0, 0, 255, 0, 0, 0, 64, 0, 0, 0};
    std::vector<uint8_t> j1 = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0};
    std::vector<float> w1 = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.5f, 0, 0, 0};
    int aj0 = a.packed(j0, UB, 4, "VEC4"), aw0 = a.packed(w0, UB, 4, "VEC4", true);
    int aj1 = a.packed(j1, UB, 4, "VEC4"), aw1 = a.packed(w1, F, 4, "VEC4");
    // Mesh 0, primitive 1: a strip without indices, ushort joints, normalized ushort weights.
    std::vector<float> p1 = {2, 0, 0, 3, 0, 0, 2, 1, 0, 3, 1, 0};
    int pos1 = a.packed(p1, F, 4, "VEC3", false, minmax3(p1));
    std::vector<float> d10 = {0, 0, 0.5f, 0, 0, 0.5f, 0, 0, 0.5f, 0, 0, 0.5f}, d11(12, 0.0f);
    int t10 = a.packed(d10, F, 4, "VEC3", false, minmax3(d10)), t11 = a.packed(d11, F, 4, "VEC3", false, minmax3(d11));
    std::vector<uint16_t> j10 = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    std::vector<uint16_t> w10 = {65535, 0, 0, 0, 65535, 0, 0, 0, 65535, 0, 0, 0, 65535, 0, 0, 0};
    int aj10 = a.packed(j10, US, 4, "VEC4"), aw10 = a.packed(w10, US, 4, "VEC4", true);
    // Mesh 1: one triangle, POSITION and TEXCOORD_0 interleaved (stride 20), one target.
    std::vector<float> inter = {0, 0, 0, 0.1f, 0.9f, 1, 0, 0, 0.2f, 0.8f, 0, 1, 0, 0.3f, 0.7f};
    int iv = a.view(inter.data(), inter.size() * 4, 20);
    std::vector<float> p2 = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    std::ostringstream ip, iu;
    ip << "{\"bufferView\":" << iv << ",\"componentType\":" << F << ",\"count\":3,\"type\":\"VEC3\"" << minmax3(p2) << "}";
    iu << "{\"bufferView\":" << iv << ",\"byteOffset\":12,\"componentType\":" << F << ",\"count\":3,\"type\":\"VEC2\"}";
    int pos2 = a.accessor(ip.str()), uv2 = a.accessor(iu.str());
    std::vector<float> d2 = {0, 1, 0, 0, 1, 0, 0, 1, 0};
    int t20 = a.packed(d2, F, 3, "VEC3", false, minmax3(d2));
    // Skin: inverse bind matrices T(-0.5,0,0) and T(0,-1,0).
    a.target = 0;
    std::vector<float> ibm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -0.5f, 0, 0, 1,
                              1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1};
    int aibm = a.packed(ibm, F, 2, "MAT4");
    // Animation.
    std::vector<float> rt(ROT_T, ROT_T + 3);
    int in_rot = a.packed(rt, F, 3, "SCALAR", false, ",\"min\":[0],\"max\":[2]");
    std::vector<float> rv;
    for (int k = 0; k < 3; k++) {
        double h = ROT_A[k] * PI / 360.0;
        float q[3][4] = {{0, 0, ROT_IN[k][0], ROT_IN[k][1]},
                         {0, 0, (float)std::sin(h), (float)std::cos(h)},
                         {0, 0, ROT_OUT[k][0], ROT_OUT[k][1]}};
        for (auto &e : q) rv.insert(rv.end(), e, e + 4);
    }
    int out_rot = a.packed(rv, F, 9, "VEC4");
    std::vector<float> wt = {0, 2};
    int in_w = a.packed(wt, F, 2, "SCALAR", false, ",\"min\":[0],\"max\":[2]");
    std::vector<uint8_t> wv = {0, 255, 255, 51};
    int out_w = a.packed(wv, UB, 4, "SCALAR", true);
    std::vector<float> tt = {0, 1.5f};
    int in_t = a.packed(tt, F, 2, "SCALAR", false, ",\"min\":[0],\"max\":[1.5]");
    std::vector<float> tv = {0, 0, 0, 0, 0, 5};
    int out_t = a.packed(tv, F, 2, "VEC3");
    double h = 200.0 * PI / 360.0;
    std::vector<float> r4 = {0, 0, 0, 1, 0, 0, (float)std::sin(h), (float)std::cos(h)};
    int out_r4 = a.packed(r4, F, 2, "VEC4");

    std::ostringstream j;
    j << "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
      << "\"nodes\":["
      << "{\"name\":\"root\",\"matrix\":[0,2,0,0,-2,0,0,0,0,0,2,0,1,2,3,1],\"children\":[1,2,4]},"
      << "{\"name\":\"joint0\",\"translation\":[0.5,0,0],\"children\":[3]},"
      << "{\"name\":\"skinned\",\"mesh\":0,\"skin\":0,\"translation\":[100,0,0]},"
      << "{\"name\":\"joint1\",\"matrix\":[1,0,0,0,0,1,0,0,0,0,1,0,0,1,0,1]},"
      << "{\"name\":\"morphed\",\"mesh\":1,\"scale\":[1,2,1]}],"
      << "\"skins\":[{\"joints\":[1,3],\"inverseBindMatrices\":" << aibm << "}],"
      << "\"materials\":[{\"name\":\"blue\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.2,0.4,0.6,1]}}],"
      << "\"meshes\":["
      << "{\"name\":\"body\",\"primitives\":["
      << "{\"attributes\":{\"POSITION\":" << pos0 << ",\"JOINTS_0\":" << aj0 << ",\"WEIGHTS_0\":" << aw0
      << ",\"JOINTS_1\":" << aj1 << ",\"WEIGHTS_1\":" << aw1 << "},\"indices\":" << ind0
      << ",\"material\":0,\"targets\":[{\"POSITION\":" << t00 << "},{\"POSITION\":" << t01 << "}]},"
      << "{\"attributes\":{\"POSITION\":" << pos1 << ",\"JOINTS_0\":" << aj10 << ",\"WEIGHTS_0\":" << aw10
      << "},\"mode\":5,\"targets\":[{\"POSITION\":" << t10 << "},{\"POSITION\":" << t11 << "}]}]},"
      << "{\"name\":\"flag\",\"weights\":[0.5],\"primitives\":[{\"attributes\":{\"POSITION\":" << pos2
      << ",\"TEXCOORD_0\":" << uv2 << "},\"targets\":[{\"POSITION\":" << t20 << "}]}]}],"
      << "\"animations\":[{\"name\":\"wave\",\"samplers\":["
      << "{\"input\":" << in_rot << ",\"output\":" << out_rot << ",\"interpolation\":\"CUBICSPLINE\"},"
      << "{\"input\":" << in_w << ",\"output\":" << out_w << "},"
      << "{\"input\":" << in_t << ",\"output\":" << out_t << ",\"interpolation\":\"STEP\"},"
      << "{\"input\":" << in_w << ",\"output\":" << out_r4 << ",\"interpolation\":\"LINEAR\"}],"
      << "\"channels\":["
      << "{\"sampler\":0,\"target\":{\"node\":1,\"path\":\"rotation\"}},"
      << "{\"sampler\":1,\"target\":{\"node\":2,\"path\":\"weights\"}},"
      << "{\"sampler\":2,\"target\":{\"node\":4,\"path\":\"translation\"}},"
      << "{\"sampler\":3,\"target\":{\"node\":4,\"path\":\"rotation\"}}]}],"
      << "\"accessors\":[" << join(a.accessors) << "],"
      << "\"bufferViews\":[" << join(a.views) << "],"
      << "\"buffers\":[{\"uri\":\"asset.bin\",\"byteLength\":" << a.bin.size() << "}]}";
    return j.str();
}

void write_file(const std::string &path, const std::string &data)
{
    std::ofstream f(path, std::ios::binary);
    f.write(data.data(), (std::streamsize)data.size());
}

// ------------------------------------------------------------ closed forms

struct V3 {
    double x, y, z;
};
V3 add(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 scale(V3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
V3 rotz(V3 p, double deg)
{
    double r = deg * PI / 180.0, c = std::cos(r), s = std::sin(r);
    return {c * p.x - s * p.y, s * p.x + c * p.y, p.z};
}
// The root's matrix: translate (1,2,3), rotate 90 degrees about Z, scale 2.
V3 root(V3 p) { return {1 - 2 * p.y, 2 + 2 * p.x, 3 + 2 * p.z}; }

// Joint 0's angle: the Hermite curve of the quaternion's z and w (tangents times
// the key interval); the rotation is about Z whatever the normalisation.
double joint_angle(double t)
{
    if (t <= ROT_T[0]) return ROT_A[0];
    if (t >= ROT_T[2]) return ROT_A[2];
    int k = t < ROT_T[1] ? 0 : 1;
    double td = (double)ROT_T[k + 1] - ROT_T[k], s = (t - ROT_T[k]) / td;
    double z0 = (float)std::sin(ROT_A[k] * PI / 360), w0 = (float)std::cos(ROT_A[k] * PI / 360);
    double z1 = (float)std::sin(ROT_A[k + 1] * PI / 360), w1 = (float)std::cos(ROT_A[k + 1] * PI / 360);
    double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s;
    double h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
    double z = h00 * z0 + h10 * td * ROT_OUT[k][0] + h01 * z1 + h11 * td * ROT_IN[k + 1][0];
    double w = h00 * w0 + h10 * td * ROT_OUT[k][1] + h01 * w1 + h11 * td * ROT_IN[k + 1][1];
    return 2 * std::atan2(z, w) * 180 / PI;
}

// Joint 0 and joint 1 times their inverse bind matrices, applied to p.
V3 skin_a(V3 p, double th) { return root(add({0.5, 0, 0}, rotz(add(p, {-0.5, 0, 0}), th))); }
V3 skin_b(V3 p, double th) { return root(add({0.5, 0, 0}, rotz(p, th))); }

std::vector<V3> expected(double t)
{
    std::vector<V3> out;
    double th = joint_angle(t);
    double mw0 = t / 2, mw1 = 1 - 0.4 * t;  // node 2's weights (LINEAR, 0..2 s)
    if (t > 2) { mw0 = 1; mw1 = 0.2; }
    // primitive 0
    V3 p0[4] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    double ja[4] = {1, 128 / 255.0, 0, 64 / 255.0}, jb[4] = {0, 127 / 255.0, 1, 0.5};
    for (int i = 0; i < 4; i++) {
        V3 p = p0[i];
        if (i == 2) p.z += mw0 * 1.0;
        p.z += mw1 * (double)(0.1f * (float)i);
        double sum = ja[i] + jb[i];
        out.push_back(add(scale(skin_a(p, th), ja[i] / sum), scale(skin_b(p, th), jb[i] / sum)));
    }
    // primitive 1 (strip), all on joint 1
    V3 p1[4] = {{2, 0, 0}, {3, 0, 0}, {2, 1, 0}, {3, 1, 0}};
    for (V3 p : p1) {
        p.z += 0.5 * mw0;
        out.push_back(skin_b(p, th));
    }
    // mesh 1 on node 4: default weight 0.5, scale (1,2,1), LINEAR rotation -160 deg
    // along the shorter arc, STEP translation
    double th4 = -160.0 * std::min(1.0, std::max(0.0, t / 2));
    V3 tr = t >= 1.5 ? V3{0, 0, 5} : V3{0, 0, 0};
    V3 p2[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    for (V3 p : p2) {
        p.y += 0.5;
        p.y *= 2;
        out.push_back(root(add(tr, rotz(p, th4))));
    }
    return out;
}

// ------------------------------------------------------------ helpers

int run_cmd(int (*cmd)(int, char **), std::vector<std::string> args)
{
    std::vector<char *> argv;
    for (std::string &s : args) argv.push_back(&s[0]);
    argv.push_back(nullptr);
    return cmd((int)args.size(), argv.data());
}

struct Chunks {
    std::vector<std::string> types;
    std::vector<std::vector<unsigned char>> data;
};

int on_chunk(void *user, const char type[4], const void *payload, uint32_t size)
{
    Chunks *c = (Chunks *)user;
    c->types.push_back(std::string(type, 4));
    const unsigned char *p = (const unsigned char *)payload;
    c->data.emplace_back(p, p + size);
    return 0;
}

std::string open_error(const std::string &path)
{
    gltf_scene *s = nullptr;
    char err[CLI_ERR_SIZE] = "";
    if (gltf_scene_open(path.c_str(), nullptr, &s, err, sizeof err) == 0) {
        gltf_scene_close(s);
        return "";
    }
    return err;
}

void check_error(const std::string &dir, const std::string &name, const std::string &json,
                 const std::vector<std::string> &needles)
{
    std::string path = dir + "/" + name + ".gltf";
    write_file(path, json);
    std::string e = open_error(path);
    if (getenv("TEST_GLTF_VERBOSE")) fprintf(stderr, "%s\n", e.c_str());
    CHECK_MSG(!e.empty(), "%s was accepted", name.c_str());
    for (const std::string &n : needles)
        CHECK_MSG(e.find(n) != std::string::npos, "%s: message '%s' lacks '%s'", name.c_str(), e.c_str(), n.c_str());
}

std::string replace_once(std::string s, const std::string &a, const std::string &b)
{
    size_t at = s.find(a);
    if (at == std::string::npos) return s + "<<no " + a + ">>";
    return s.replace(at, a.size(), b);
}

}  // namespace

int main()
{
    char tmpl[] = "/tmp/meshlift_gltf_XXXXXX";
    if (!mkdtemp(tmpl)) {
        perror("mkdtemp");
        return 1;
    }
    std::string dir = tmpl;
    Asset asset;
    std::string json = build_asset(asset);
    std::string gltf = dir + "/asset.gltf";
    write_file(dir + "/asset.bin", std::string(asset.bin.begin(), asset.bin.end()));
    write_file(gltf, json);

    // ---- the bake against the closed forms
    gltf_scene *scene = nullptr;
    char err[CLI_ERR_SIZE] = "";
    int opened = gltf_scene_open(gltf.c_str(), nullptr, &scene, err, sizeof err);
    CHECK_MSG(opened == 0, "%s", err);
    if (opened != 0) TEST_MAIN_END("test_gltf");
    CHECK(gltf_scene_vertex_count(scene) == 11);
    uint32_t tri_count = 0;
    const uint32_t *tri = gltf_scene_triangles(scene, &tri_count);
    CHECK(tri_count == 5);
    const uint32_t want_tri[15] = {0, 1, 2, 0, 2, 3, 4, 5, 6, 5, 7, 6, 8, 9, 10};
    for (int i = 0; i < 15 && tri_count == 5; i++) CHECK_MSG(tri[i] == want_tri[i], "triangle index %d: %u", i, tri[i]);
    uint32_t num = 0, den = 0;
    gltf_scene_fps(scene, &num, &den);
    CHECK_MSG(num == 2 && den == 1, "key rate %u/%u (keys every 0.5 s)", num, den);
    CHECK(gltf_scene_frame_count(scene) == 5);
    CHECK(std::string(gltf_scene_animation_name(scene)) == "wave");
    const double times[] = {0.0, 0.3, 0.5, 0.8, 1.2, 1.49, 1.5, 1.75, 2.0};
    std::vector<float> xyz(33);
    double worst = 0;
    for (double t : times) {
        CHECK(gltf_scene_eval(scene, t, xyz.data(), err, sizeof err) == 0);
        std::vector<V3> e = expected(t);
        for (int v = 0; v < 11; v++) {
            double d = std::fabs(xyz[3 * v] - e[v].x) + std::fabs(xyz[3 * v + 1] - e[v].y) + std::fabs(xyz[3 * v + 2] - e[v].z);
            worst = std::max(worst, d);
            CHECK_MSG(d < 1e-5, "t %g vertex %d: baked %g %g %g, expected %g %g %g", t, v, xyz[3 * v],
                      xyz[3 * v + 1], xyz[3 * v + 2], e[v].x, e[v].y, e[v].z);
        }
    }
    fprintf(stderr, "test_gltf: bake vs closed forms: largest difference %.3g\n", worst);
    // frames: the key rate, first and last key included
    for (uint32_t k = 0; k < 5; k++) CHECK(std::fabs(gltf_scene_frame_time(scene, k) - 0.5 * k) < 1e-12);
    // the parts table
    CHECK(gltf_scene_chunk_count(scene) == 3);
    {
        char type[4];
        const void *data;
        size_t size;
        gltf_scene_chunk(scene, 0, type, &data, &size);
        CHECK(memcmp(type, "gPRT", 4) == 0);
        std::vector<gltf_chunks::Part> parts;
        std::string why;
        CHECK_MSG(gltf_chunks::decode_parts((const unsigned char *)data, size, parts, why), "%s", why.c_str());
        CHECK(parts.size() == 3);
        if (parts.size() == 3) {
            CHECK(parts[0].node == 2 && parts[0].mesh == 0 && parts[0].primitive == 0 && parts[0].material == 0);
            CHECK(parts[0].material_name == "blue" && parts[0].mesh_name == "body" && parts[0].node_name == "skinned");
            CHECK(parts[1].first_vertex == 4 && parts[1].vertex_count == 4 && parts[1].first_index == 6 &&
                  parts[1].index_count == 6 && parts[1].mode == 5 && parts[1].material == -1);
            CHECK(parts[2].node == 4 && parts[2].mesh == 1 && parts[2].first_vertex == 8 && parts[2].index_count == 3);
        }
        gltf_scene_chunk(scene, 1, type, &data, &size);
        gltf_chunks::Attributes at;
        CHECK(memcmp(type, "gATR", 4) == 0);
        CHECK_MSG(gltf_chunks::decode_attributes((const unsigned char *)data, size, at, why), "%s", why.c_str());
        CHECK(at.has_uv && !at.has_normals && at.part_flags.size() == 3 && at.part_flags[2] == gltf_chunks::PART_UV);
        CHECK(at.uv.size() == 22 && std::fabs(at.uv[16] - 0.1f) < 1e-7 && std::fabs(at.uv[21] - 0.7f) < 1e-7);
    }
    gltf_scene_close(scene);

    // ---- through the command line: bake at 30 fps, lossless
    std::string mlf = dir + "/asset.mlf", glb = dir + "/asset.glb";
    CHECK(run_cmd(cmd_encode, {gltf, "-o", mlf, "--lossless", "--fps", "30"}) == 0);
    CHECK(run_cmd(cmd_encode, {gltf, "-o", dir + "/r.mlf", "--reorder"}) == CLI_EXIT_USAGE);
    CHECK(run_cmd(cmd_decode, {mlf, "-o", glb}) == 0);
    CHECK(run_cmd(cmd_decode, {mlf, "-o", dir + "/asset_json.gltf"}) == 0);
    mlf_source *src = nullptr;
    Chunks chunks;
    CHECK_MSG(mlf_source_open_ex(mlf.c_str(), nullptr, nullptr, on_chunk, &chunks, &src, err, sizeof err) == 0, "%s", err);
    std::vector<std::vector<float>> decoded;
    if (src) {
        const ml_stream_info *info = mlf_source_info(src);
        CHECK(info->vertex_count == 11 && info->fps_num == 30 && info->fps_den == 1 && info->frame_count == 61);
        gltf_import_options opt;
        memset(&opt, 0, sizeof opt);
        opt.fps_num = 30;
        opt.fps_den = 1;
        CHECK(gltf_scene_open(gltf.c_str(), &opt, &scene, err, sizeof err) == 0);
        double half_step = 0.5 * info->grid_step * (1 + 1e-5), worst_grid = 0, worst_closed = 0;
        std::vector<float> baked(33);
        int got;
        while ((got = mlf_source_next(src, xyz.data(), err, sizeof err)) == 1) {
            uint32_t k = (uint32_t)decoded.size();
            gltf_scene_frame(scene, k, baked.data(), err, sizeof err);
            std::vector<V3> e = expected(k / 30.0);
            for (int i = 0; i < 33; i++) worst_grid = std::max(worst_grid, (double)std::fabs(xyz[i] - baked[i]));
            for (int v = 0; v < 11; v++)
                worst_closed = std::max(worst_closed, std::fabs(baked[3 * v] - e[v].x) + std::fabs(baked[3 * v + 1] - e[v].y) +
                                                          std::fabs(baked[3 * v + 2] - e[v].z));
            decoded.push_back(xyz);
        }
        CHECK_MSG(got == 0, "%s", err);
        CHECK(decoded.size() == 61);
        CHECK_MSG(worst_grid <= half_step, "lossless: decoded off the baked frame by %g (half a grid step %g)",
                  worst_grid, half_step);
        CHECK_MSG(worst_closed < 1e-5, "30 fps frames vs closed forms: %g", worst_closed);
        fprintf(stderr, "test_gltf: lossless round trip: largest error %.3g, half grid step %.3g\n", worst_grid, half_step);
        gltf_scene_close(scene);
        mlf_source_close(src);
    }
    CHECK(chunks.types.size() == 3 && chunks.types[0] == "gPRT" && chunks.types[1] == "gATR" && chunks.types[2] == "gMAT");

    // ---- the exported .glb in tinygltf: base + target k is frame k
    for (const std::string &out : {glb, dir + "/asset_json.gltf"}) {
        tinygltf::Model m;
        tinygltf::TinyGLTF loader;
        std::string e, w;
        bool ok = out == glb ? loader.LoadBinaryFromFile(&m, &e, &w, out) : loader.LoadASCIIFromFile(&m, &e, &w, out);
        CHECK_MSG(ok, "%s: %s", out.c_str(), e.c_str());
        if (!ok || decoded.size() != 61) continue;
        CHECK(m.meshes.size() == 2 && m.nodes.size() == 2 && m.animations.size() == 1);
        CHECK(m.meshes[0].primitives.size() == 2 && m.meshes[0].name == "body");
        CHECK(m.materials.size() >= 1 && m.materials[0].name == "blue" &&
              std::fabs(m.materials[0].pbrMetallicRoughness.baseColorFactor[1] - 0.4) < 1e-6);
        const tinygltf::Animation &an = m.animations[0];
        CHECK(an.samplers.size() == 1 && an.samplers[0].interpolation == "STEP" && an.channels.size() == 2);
        auto floats = [&](int acc) {
            const tinygltf::Accessor &a = m.accessors[acc];
            const tinygltf::BufferView &bv = m.bufferViews[a.bufferView];
            int n = tinygltf::GetNumComponentsInType(a.type);
            std::vector<float> v((size_t)a.count * n);
            memcpy(v.data(), m.buffers[bv.buffer].data.data() + bv.byteOffset + a.byteOffset, v.size() * 4);
            return v;
        };
        std::vector<float> key_times = floats(an.samplers[0].input), weights = floats(an.samplers[0].output);
        CHECK(key_times.size() == 61 && weights.size() == 61 * 61);
        bool one_hot = true;
        for (size_t k = 0; k < key_times.size() && weights.size() == 61 * 61; k++) {
            one_hot = one_hot && std::fabs(key_times[k] - k / 30.0) < 1e-6;
            for (size_t j = 0; j < 61; j++) one_hot = one_hot && weights[k * 61 + j] == (j == k ? 1.0f : 0.0f);
        }
        CHECK(one_hot);
        double worst_re = 0;
        uint32_t first = 0;
        bool bounds = true;
        for (const tinygltf::Mesh &mesh : m.meshes)
            for (const tinygltf::Primitive &p : mesh.primitives) {
                int pa = p.attributes.at("POSITION");
                bounds = bounds && m.accessors[pa].minValues.size() == 3 && m.accessors[pa].maxValues.size() == 3;
                std::vector<float> base = floats(pa);
                CHECK(p.targets.size() == 61 && mesh.weights.size() == 61);
                for (size_t k = 0; k < p.targets.size() && k < 61; k++) {
                    int ta = p.targets[k].at("POSITION");
                    bounds = bounds && m.accessors[ta].minValues.size() == 3;
                    std::vector<float> d = floats(ta);
                    for (size_t i = 0; i < base.size(); i++)
                        worst_re = std::max(worst_re, (double)std::fabs(base[i] + d[i] - decoded[k][3 * first + i]));
                }
                first += (uint32_t)base.size() / 3;
            }
        CHECK(first == 11);
        CHECK(bounds);
        CHECK_MSG(worst_re < 1e-5, "%s: base + target differs from the decoded frame by %g", out.c_str(), worst_re);
        CHECK(m.meshes[1].primitives[0].attributes.count("TEXCOORD_0") == 1);
    }
    // ---- the exported .glb re-imports (our importer) to the decoded frames
    if (gltf_scene_open(glb.c_str(), nullptr, &scene, err, sizeof err) == 0) {
        gltf_scene_fps(scene, &num, &den);
        CHECK(num == 30 && den == 1 && gltf_scene_frame_count(scene) == 61 && gltf_scene_vertex_count(scene) == 11);
        double worst_re = 0;
        for (uint32_t k = 0; k < gltf_scene_frame_count(scene) && k < decoded.size(); k++) {
            gltf_scene_frame(scene, k, xyz.data(), err, sizeof err);
            for (int i = 0; i < 33; i++) worst_re = std::max(worst_re, (double)std::fabs(xyz[i] - decoded[k][i]));
        }
        CHECK_MSG(worst_re < 1e-5, "re-import differs by %g", worst_re);
        fprintf(stderr, "test_gltf: re-import of the .glb: largest difference %.3g\n", worst_re);
        gltf_scene_close(scene);
    } else {
        CHECK_MSG(0, "%s", err);
    }

    // ---- unsupported or broken input, each message naming the file and the element
    check_error(dir, "points", replace_once(json, "\"mode\":5", "\"mode\":0"), {"points.gltf", "mesh 0 ('body') primitive 1", "POINTS"});
    check_error(dir, "lines", replace_once(json, "\"mode\":5", "\"mode\":1"), {"lines.gltf", "LINES"});
    // Draco and meshopt: refused when required; the uncompressed fallback is read otherwise
    std::string draco = replace_once(json, "\"mode\":5", "\"mode\":5,\"extensions\":{\"KHR_draco_mesh_compression\":{\"bufferView\":0,\"attributes\":{\"POSITION\":0}}}");
    check_error(dir, "draco", replace_once(draco, "\"asset\":{", "\"extensionsUsed\":[\"KHR_draco_mesh_compression\"],\"extensionsRequired\":[\"KHR_draco_mesh_compression\"],\"asset\":{"),
                {"draco.gltf", "mesh 0 ('body') primitive 1", "KHR_draco_mesh_compression"});
    write_file(dir + "/draco_fallback.gltf", draco);
    CHECK(open_error(dir + "/draco_fallback.gltf").empty());
    check_error(dir, "meshopt", replace_once(replace_once(json, "{\"buffer\":0,", "{\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteLength\":48,\"byteStride\":12,\"count\":4,\"mode\":\"ATTRIBUTES\"}},\"buffer\":0,"),
                                             "\"asset\":{", "\"extensionsUsed\":[\"EXT_meshopt_compression\"],\"extensionsRequired\":[\"EXT_meshopt_compression\"],\"asset\":{"),
                {"meshopt.gltf", "buffer view 0", "EXT_meshopt_compression"});
    check_error(dir, "cycle", replace_once(json, "\"matrix\":[1,0,0,0,0,1,0,0,0,0,1,0,0,1,0,1]}", "\"matrix\":[1,0,0,0,0,1,0,0,0,0,1,0,0,1,0,1],\"children\":[1]}"),
                {"cycle.gltf", "node 1 has two parents"});
    check_error(dir, "nobuffer", replace_once(json, "asset.bin", "missing.bin"), {"nobuffer.gltf", "missing.bin"});
    {
        // the first primitive's JOINTS_0 pointed at its WEIGHTS_0 (normalized unsigned bytes): joints
        // are indices, refused by type (a float joint once reached an out-of-range conversion)
        std::string j = json;
        size_t at = j.find("\"JOINTS_0\":"), wt = j.find("\"WEIGHTS_0\":", at);
        CHECK(at != std::string::npos && wt != std::string::npos);
        if (at != std::string::npos && wt != std::string::npos) {
            size_t js = at + 11, je = j.find_first_not_of("0123456789", js);
            size_t ws = wt + 12, we = j.find_first_not_of("0123456789", ws);
            j.replace(js, je - js, j.substr(ws, we - ws));
            check_error(dir, "jointtype", j, {"jointtype.gltf", "JOINTS_0 must be unsigned byte or short"});
        }
    }
    // the sparse morph target's accessor (no buffer view: zeros) grown to 2^28 elements: refused
    // by its count before its values are allocated
    check_error(dir, "hugetarget", replace_once(json, "\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[0,0,1],",
                                                "\"count\":268435456,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[0,0,1],"),
                {"hugetarget.gltf", "target 0: POSITION count differs"});
    {
        // the first primitive's POSITION an accessor of its own without a buffer view and 2^28
        // elements (added last): refused before its values are allocated
        std::string j = json;
        size_t open = j.find("\"accessors\":[") + 12, i = open, n = 0;
        int depth = 0;
        for (; i < j.size(); i++) {
            if (j[i] == '[' || j[i] == '{') { if (depth == 1 && j[i] == '{') n++; depth++; }
            if (j[i] == ']' || j[i] == '}') { if (--depth == 0) break; }
        }
        CHECK(i < j.size());
        j.insert(i, ",{\"componentType\":5126,\"count\":268435456,\"type\":\"VEC3\"}");
        size_t at = j.find("\"POSITION\":") + 11, end = j.find_first_not_of("0123456789", at);
        j.replace(at, end - at, std::to_string(n));
        check_error(dir, "hugezeros", j, {"hugezeros.gltf", "accessor " + std::to_string(n), "268435456 elements",
                                          "without a buffer view"});
    }
    {
        // index 9 in a primitive of 4 vertices
        // the index buffer view comes right after the 48 bytes of positions
        Asset b2;
        std::string j2 = build_asset(b2);
        std::vector<unsigned char> bin = b2.bin;
        bin[48 + 2] = 9;
        write_file(dir + "/badindex.bin", std::string(bin.begin(), bin.end()));
        check_error(dir, "badindex", replace_once(j2, "asset.bin", "badindex.bin"), {"badindex.gltf", "mesh 0 ('body') primitive 0", "index 9", "out of range"});
    }
    {
        gltf_import_options opt;
        memset(&opt, 0, sizeof opt);
        opt.animation = "nosuch";
        CHECK(gltf_scene_open(gltf.c_str(), &opt, &scene, err, sizeof err) != 0 && strstr(err, "nosuch") && strstr(err, "0 'wave'"));
        opt.animation = "0";
        CHECK(gltf_scene_open(gltf.c_str(), &opt, &scene, err, sizeof err) == 0);
        gltf_scene_close(scene);
    }
    // a fan becomes triangles (v1 v2 v0), (v2 v3 v0); a scene that is not there is named
    {
        std::string fan = dir + "/fan.gltf";
        write_file(fan, replace_once(json, "\"mode\":5", "\"mode\":6"));
        CHECK_MSG(gltf_scene_open(fan.c_str(), nullptr, &scene, err, sizeof err) == 0, "%s", err);
        if (scene) {
            tri = gltf_scene_triangles(scene, &tri_count);
            const uint32_t want[6] = {5, 6, 4, 6, 7, 4};
            CHECK(tri_count == 5 && memcmp(tri + 6, want, sizeof want) == 0);
            gltf_scene_close(scene);
            scene = nullptr;
        }
        gltf_import_options opt;
        memset(&opt, 0, sizeof opt);
        opt.scene = "1";
        CHECK(gltf_scene_open(gltf.c_str(), &opt, &scene, err, sizeof err) != 0 && strstr(err, "scene 1 does not exist"));
    }
    // a stream without the chunks (OBJ or PC2 input) exports as one mesh, default material
    {
        gltf_writer *w = nullptr;
        const uint32_t t1[3] = {0, 1, 2};
        const float f0[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0}, f1[9] = {0, 0, 1, 1, 0, 1, 0, 1, 1};
        std::string out = dir + "/plain.glb";
        CHECK(gltf_writer_open(out.c_str(), 0, 3, t1, 1, 25, 1, &w, err, sizeof err) == 0);
        if (w) {
            gltf_writer_frame(w, f0, err, sizeof err);
            gltf_writer_frame(w, f1, err, sizeof err);
            CHECK_MSG(gltf_writer_finish(w, err, sizeof err) == 0, "%s", err);
            tinygltf::Model m;
            tinygltf::TinyGLTF loader;
            std::string e, wn;
            CHECK_MSG(loader.LoadBinaryFromFile(&m, &e, &wn, out), "%s", e.c_str());
            CHECK(m.meshes.size() == 1 && m.meshes[0].primitives.size() == 1 && m.materials.size() == 1 &&
                  m.materials[0].name == "meshlift default" && m.meshes[0].primitives[0].targets.size() == 2 &&
                  m.meshes[0].primitives[0].attributes.count("NORMAL") == 1);
        }
    }
    // past 256 frames the one-hot weights are a sparse accessor; it re-imports
    {
        gltf_writer *w = nullptr;
        const uint32_t t1[3] = {0, 1, 2};
        std::string out = dir + "/long.glb";
        const uint32_t F = 300;
        CHECK(gltf_writer_open(out.c_str(), 0, 3, t1, 1, 30, 1, &w, err, sizeof err) == 0);
        for (uint32_t k = 0; w && k < F; k++) {
            const float f[9] = {0, 0, 0.01f * k, 1, 0, 0, 0, 1, -0.02f * k};
            gltf_writer_frame(w, f, err, sizeof err);
        }
        if (w) CHECK_MSG(gltf_writer_finish(w, err, sizeof err) == 0, "%s", err);
        CHECK_MSG(gltf_scene_open(out.c_str(), nullptr, &scene, err, sizeof err) == 0, "%s", err);
        if (scene) {
            CHECK(gltf_scene_frame_count(scene) == F);
            double worst_long = 0;
            float f[9];
            for (uint32_t k = 0; k < F && k < gltf_scene_frame_count(scene); k++) {
                gltf_scene_frame(scene, k, f, err, sizeof err);
                worst_long = std::max(worst_long, (double)std::fabs(f[2] - 0.01f * k) + std::fabs(f[8] + 0.02f * k) + std::fabs(f[3] - 1));
            }
            CHECK_MSG(worst_long < 1e-5, "%u-frame export re-imports off by %g", F, worst_long);
            gltf_scene_close(scene);
            scene = nullptr;
        }
    }
    std::string cmd = "rm -rf '" + dir + "'";
    if (getenv("TEST_GLTF_KEEP"))  // to look at (or validate) the files written
        fprintf(stderr, "test_gltf: files kept in %s\n", dir.c_str());
    else if (system(cmd.c_str()) != 0) fprintf(stderr, "test_gltf: could not remove %s\n", dir.c_str());
    TEST_MAIN_END("test_gltf");
}
