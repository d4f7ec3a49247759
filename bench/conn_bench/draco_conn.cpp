/* draco_conn: the bytes Draco's edgebreaker spends on connectivity alone, for the
 * comparison with meshlift's CONN chunk (bench/conn_bench/README.md).
 *
 *   draco_conn MESH.obj ...     one line per mesh and method
 *
 * Method: Draco writes a mesh as header, connectivity, then attributes. A subclass
 * of draco::MeshEdgebreakerEncoder wraps EncodeConnectivity() and takes the size of
 * the output buffer before and after it, so the number is exactly the connectivity
 * section: the edgebreaker symbols, split and hole data, and (for the valence
 * variant) its valence contexts, with no header and no position data. Positions
 * are still given (quantized to 14 bits) because the encoder needs an attribute;
 * they are coded after the measured section and do not change it.
 * Methods: Draco speed 0 (its "valence" edgebreaker, the smallest) and speed 5
 * ("standard" edgebreaker, draco_encoder's -cl 5). */
#include <draco/compression/config/encoder_options.h>
#include <draco/compression/mesh/mesh_edgebreaker_encoder.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>

#include <cstdio>
#include <cstdlib>
#include <memory>

extern "C" {
#include "obj.h"
}

namespace {

class MeasuringEncoder : public draco::MeshEdgebreakerEncoder {
 public:
  size_t conn_bytes = 0;

 protected:
  draco::Status EncodeConnectivity() override {
    size_t before = buffer()->size();
    draco::Status s = draco::MeshEdgebreakerEncoder::EncodeConnectivity();
    conn_bytes = buffer()->size() - before;
    return s;
  }
};

std::unique_ptr<draco::Mesh> make_mesh(const obj_mesh &m, int *pos_att) {
  std::unique_ptr<draco::Mesh> d(new draco::Mesh());
  d->set_num_points(m.vertex_count);
  d->SetNumFaces(m.triangle_count);
  for (uint32_t t = 0; t < m.triangle_count; t++) {
    draco::Mesh::Face f;
    for (int c = 0; c < 3; c++) f[c] = draco::PointIndex(m.triangles[3 * t + c]);
    d->SetFace(draco::FaceIndex(t), f);
  }
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
  *pos_att = d->AddAttribute(ga, true, m.vertex_count);
  for (uint32_t v = 0; v < m.vertex_count; v++)
    d->attribute(*pos_att)->SetAttributeValue(draco::AttributeValueIndex(v), m.xyz + 3 * v);
  return d;
}

}  // namespace

int main(int argc, char **argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: draco_conn MESH.obj ...\n");
    return 2;
  }
  for (int i = 1; i < argc; i++) {
    obj_mesh m;
    char err[512];
    if (obj_read_mesh(argv[i], &m, err, sizeof(err)) != 0) {
      std::fprintf(stderr, "draco_conn: %s\n", err);
      return 1;
    }
    int att = 0;
    std::unique_ptr<draco::Mesh> mesh = make_mesh(m, &att);
    const int speeds[2] = {0, 5};
    for (int k = 0; k < 2; k++) {
      draco::EncoderOptions opt = draco::EncoderOptions::CreateDefaultOptions();
      opt.SetSpeed(speeds[k], speeds[k]);
      opt.SetAttributeInt(att, "quantization_bits", 14);
      MeasuringEncoder enc;
      enc.SetMesh(*mesh);
      draco::EncoderBuffer buf;
      draco::Status s = enc.Encode(opt, &buf);
      if (!s.ok()) {
        std::fprintf(stderr, "draco_conn: %s: %s\n", argv[i], s.error_msg());
        return 1;
      }
      std::printf("%s\tdraco-speed%d\t%u\t%u\t%zu\t%.4f\t%zu\n", argv[i], speeds[k], m.vertex_count,
                  m.triangle_count, enc.conn_bytes, 8.0 * enc.conn_bytes / m.vertex_count, buf.size());
    }
    obj_mesh_free(&m);
  }
  return 0;
}
