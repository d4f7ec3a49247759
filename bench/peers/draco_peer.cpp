/* draco_peer: Google Draco (Debian's libdraco) coding every frame as a mesh of its
 * own, the way a glTF animation of KHR_draco_mesh_compression meshes would be sent.
 *
 * Settings: position quantization qp = 6..16 bits (Draco quantizes each frame in its
 * own bounding box; below 8 bits so that KG 1% lies inside the measured range), and compression level cl = 10 and 7 in draco_encoder's terms.
 * Draco's library API takes a *speed* instead: draco_encoder sets
 * SetSpeedOptions(10 - cl, 10 - cl), so cl 10 = speed 0 (slowest, smallest) and
 * cl 7 = speed 3 (the tool's default); both use the edgebreaker connectivity coder
 * (only speed 10 selects the sequential one). Every byte is counted: each frame's
 * Draco buffer, which repeats the connectivity as the format requires, plus a 4-byte
 * length per frame to delimit them.
 *
 * Vertex order: edgebreaker renumbers points in its traversal order, so the decoded
 * vertices must be matched back before the error is measured. The traversal depends
 * on the connectivity (and the settings), not on the positions, so for each setting
 * one extra, uncounted and untimed encoding of the same mesh with positions that
 * spell out each vertex's index gives the map from decoded point to original vertex
 * (point_map). That the same map holds for the measured streams is checked on every
 * decoded frame: after mapping, every vertex must lie within half a quantization
 * step (per axis, in that frame's box) of its original, and in frame 0 the decoded
 * faces must be the original faces. A mismatch aborts the run rather than report a
 * wrong error. (Matching by nearest position would not do: at 8 bits the error is
 * comparable to the spacing of vertices, and a wrong match understates the error.) */
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "peer_common.h"

namespace {

struct Frames {
    std::vector<draco::EncoderBuffer> buf;
    size_t bytes = 0;
};

/* A Draco mesh with the sequence's triangles and one position value per vertex. */
std::unique_ptr<draco::Mesh> make_mesh(const peer_seq &s, int *pos_att)
{
    std::unique_ptr<draco::Mesh> m(new draco::Mesh());
    m->set_num_points(s.V);
    m->SetNumFaces(s.T);
    for (uint32_t t = 0; t < s.T; t++) {
        draco::Mesh::Face f;
        for (int c = 0; c < 3; c++) f[c] = draco::PointIndex(s.tri[3 * t + c]);
        m->SetFace(draco::FaceIndex(t), f);
    }
    draco::GeometryAttribute ga;
    ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
    *pos_att = m->AddAttribute(ga, true, s.V);
    return m;
}

void set_frame(draco::Mesh &m, int pos_att, const float *xyz, uint32_t V)
{
    draco::PointAttribute *pa = m.attribute(pos_att);
    for (uint32_t i = 0; i < V; i++) pa->SetAttributeValue(draco::AttributeValueIndex(i), xyz + 3 * i);
}

void configure(draco::Encoder &enc, int qp, int cl)
{
    enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, qp);
    enc.SetSpeedOptions(10 - cl, 10 - cl);
}

std::unique_ptr<draco::Mesh> decode_buffer(const draco::EncoderBuffer &b)
{
    draco::DecoderBuffer db;
    db.Init(b.data(), b.size());
    draco::Decoder dec;
    auto so = dec.DecodeMeshFromBuffer(&db);
    if (!so.ok()) { std::fprintf(stderr, "draco_peer: decode: %s\n", so.status().error_msg()); std::exit(1); }
    return std::move(so).value();
}

/* Decoded point -> original vertex. One extra encoding with the same connectivity
 * and settings, but positions that name their vertex: vertex i at the integer point
 * (i mod b, i / b mod b, i / b^2) with b = 2^min(qp, 8), whose box spans b - 1 on the
 * x axis, so that Draco's grid step is at most 1 and each decoded position rounds
 * back to its original index. (A generic attribute carrying the index does not
 * work: it changes the traversal order.) */
std::vector<uint32_t> point_map(const peer_seq &s, int qp, int cl)
{
    int pos_att;
    const uint32_t base = 1u << std::min(qp, 8);
    if ((uint64_t)s.V > (uint64_t)base * base * base) { std::fprintf(stderr, "draco_peer: too many vertices for qp %d\n", qp); std::exit(1); }
    auto m = make_mesh(s, &pos_att);
    std::vector<float> code((size_t)s.V * 3);
    for (uint32_t i = 0; i < s.V; i++) {
        code[3 * i] = (float)(i % base);
        code[3 * i + 1] = (float)(i / base % base);
        code[3 * i + 2] = (float)(i / base / base);
    }
    set_frame(*m, pos_att, code.data(), s.V);
    draco::Encoder enc;
    configure(enc, qp, cl);
    draco::EncoderBuffer b;
    if (!enc.EncodeMeshToBuffer(*m, &b).ok()) { std::fprintf(stderr, "draco_peer: map encode failed\n"); std::exit(1); }
    auto d = decode_buffer(b);
    const draco::PointAttribute *pa = d->GetNamedAttribute(draco::GeometryAttribute::POSITION);
    std::vector<uint32_t> map(d->num_points());
    for (uint32_t p = 0; p < d->num_points(); p++) {
        float v[3];
        pa->GetMappedValue(draco::PointIndex(p), v);
        uint32_t id = (uint32_t)std::lround(v[0]) + base * ((uint32_t)std::lround(v[1]) + base * (uint32_t)std::lround(v[2]));
        if (id >= s.V) { std::fprintf(stderr, "draco_peer: bad id %u\n", id); std::exit(1); }
        map[p] = id;
    }
    return map;
}

/* Canonical form of a triangle (smallest index first, orientation kept). */
std::array<uint32_t, 3> canon(uint32_t a, uint32_t b, uint32_t c)
{
    if (b < a && b < c) return {b, c, a};
    if (c < a && c < b) return {c, a, b};
    return {a, b, c};
}

/* Checks that map turns the decoded frame t into the original mesh (see top). */
void check_frame(const peer_seq &s, const draco::Mesh &d, const std::vector<uint32_t> &map, const float *dec_pts,
                 uint32_t t, int qp, const std::vector<std::array<uint32_t, 3>> &faces)
{
    const float *orig = s.xyz + (size_t)t * s.V * 3;
    float lo[3], hi[3];
    for (int c = 0; c < 3; c++) lo[c] = hi[c] = orig[c];
    for (uint32_t i = 0; i < s.V; i++)
        for (int c = 0; c < 3; c++) { lo[c] = std::min(lo[c], orig[3 * i + c]); hi[c] = std::max(hi[c], orig[3 * i + c]); }
    double extent = std::max(hi[0] - lo[0], std::max(hi[1] - lo[1], hi[2] - lo[2]));
    double tol = 0.5 * extent / ((1 << qp) - 1) * 1.01 + 1e-6 * extent;
    if (map.size() != d.num_points()) { std::fprintf(stderr, "draco_peer: frame %u: %u points, map has %zu\n", t, d.num_points(), map.size()); std::exit(1); }
    for (uint32_t p = 0; p < d.num_points(); p++)
        for (int c = 0; c < 3; c++)
            if (std::fabs(dec_pts[3 * p + c] - orig[3 * map[p] + c]) > tol) {
                std::fprintf(stderr, "draco_peer: frame %u: point %u does not match vertex %u (qp %d)\n", t, p, map[p], qp);
                std::exit(1);
            }
    if (t == 0) {
        std::vector<std::array<uint32_t, 3>> got;
        got.reserve(d.num_faces());
        for (uint32_t f = 0; f < d.num_faces(); f++) {
            const auto &fc = d.face(draco::FaceIndex(f));
            got.push_back(canon(map[fc[0].value()], map[fc[1].value()], map[fc[2].value()]));
        }
        std::sort(got.begin(), got.end());
        if (got != faces) { std::fprintf(stderr, "draco_peer: decoded faces differ from the original ones\n"); std::exit(1); }
    }
}

} // namespace

int main(int argc, char **argv)
{
    peer_args a;
    peer_seq s;
    if (peer_parse_args(argc, argv, &a, "draco_peer") != 0) return 2;
    peer_load(&a, &s);
    const size_t n = (size_t)s.V * s.F;
    std::vector<float> dec(n * 3), orig_order(n * 3);
    std::vector<std::vector<float>> pts(s.F);
    std::vector<std::array<uint32_t, 3>> faces;
    for (uint32_t t = 0; t < s.T; t++) faces.push_back(canon(s.tri[3 * t], s.tri[3 * t + 1], s.tri[3 * t + 2]));
    std::sort(faces.begin(), faces.end());
    const int cls[2] = {10, 7};

    for (int ci = 0; ci < 2; ci++) {
        const int cl = cls[ci];
        for (int qp = 6; qp <= 16; qp += a.quick ? 5 : 1) {
            peer_row row;
            std::memset(&row, 0, sizeof row);
            std::vector<uint32_t> map = point_map(s, qp, cl);
            int pos_att;
            auto mesh = make_mesh(s, &pos_att);
            Frames fr;
            fr.buf.resize(s.F);
            /* the encoder is slow: one run gives its time; decoding is repeated */
            double t0 = peer_now();
            for (uint32_t t = 0; t < s.F; t++) {
                draco::Encoder enc;
                configure(enc, qp, cl);
                set_frame(*mesh, pos_att, s.xyz + (size_t)t * s.V * 3, s.V);
                if (!enc.EncodeMeshToBuffer(*mesh, &fr.buf[t]).ok()) { std::fprintf(stderr, "draco_peer: encode failed\n"); return 1; }
                fr.bytes += 4 + fr.buf[t].size();
            }
            {
                char name[64];
                std::snprintf(name, sizeof name, "qp%d-cl%d-frame0.drc", qp, cl);
                peer_dump(&a, name, fr.buf[0].data(), fr.buf[0].size());
            }
            row.enc_s = peer_now() - t0;
            row.dec_s = 1e30;
            std::unique_ptr<draco::Mesh> last;
            for (int r = 0; r < a.repeat; r++) {
                t0 = peer_now();
                for (uint32_t t = 0; t < s.F; t++) {
                    auto d = decode_buffer(fr.buf[t]);
                    const draco::PointAttribute *pa = d->GetNamedAttribute(draco::GeometryAttribute::POSITION);
                    std::vector<float> &out = pts[t];
                    out.resize((size_t)d->num_points() * 3);
                    for (uint32_t p = 0; p < d->num_points(); p++) pa->GetMappedValue(draco::PointIndex(p), &out[3 * p]);
                    if (t == 0) last = std::move(d);
                }
                t0 = peer_now() - t0;
                row.dec_s = std::min(row.dec_s, t0);
            }
            for (uint32_t t = 0; t < s.F; t++) {
                if (t == 0) check_frame(s, *last, map, pts[0].data(), 0, qp, faces);
                else {
                    /* same point count and per-vertex bound on every frame */
                    draco::Mesh dummy;
                    dummy.set_num_points((uint32_t)(pts[t].size() / 3));
                    check_frame(s, dummy, map, pts[t].data(), t, qp, faces);
                }
                for (uint32_t p = 0; p < map.size(); p++)
                    std::memcpy(&orig_order[((size_t)t * s.V + map[p]) * 3], &pts[t][3 * p], 3 * sizeof(float));
            }
            row.codec = "draco";
            std::snprintf(row.params, sizeof row.params, "qp=%d cl=%d speed=%d frame0=%zuB", qp, cl, 10 - cl, fr.buf[0].size());
            row.bytes = fr.bytes;
            row.err = peer_measure(&s, orig_order.data());
            row.copy_s = peer_memcpy_seconds(&s, a.repeat); /* next to the decode it is compared with */
            row.enc_latency = row.dec_latency = 1;
            peer_print_row(&a, &s, &row);
        }
    }
    peer_free(&s);
    return 0;
}
