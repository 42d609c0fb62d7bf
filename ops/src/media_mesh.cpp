// Meshes as point samples (ops/media.h, insert_media_mesh).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "ops/media.h"

namespace hv {

Status insert_media_mesh(Store* dest, const TriangleMesh& mesh, const uint8_t colour[3], const MediaQuadOptions& m,
                         const EditOptions& o, MediaMeshStats* stats) {
  MediaMeshStats st;
  const double spacing = m.spacing_m * dest->options().units_per_metre;
  if (!(spacing > 0)) return Status::invalid_argument("spacing must be positive");
  if (m.last_frame < m.first_frame || m.first_frame < 0) return Status::invalid_argument("the frame range is empty");
  // Per triangle: its subdivision, so the sample count is known before anything is written.
  std::vector<int> cuts(mesh.triangles.size(), 0);
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    if ((b - a).cross(c - a).norm() == 0) continue;  // degenerate: no area, no samples
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    cuts[f] = std::max(1, static_cast<int>(std::ceil(longest / spacing)));
    st.per_frame += static_cast<uint64_t>(cuts[f]) * cuts[f];
  }
  if (st.per_frame > m.max_samples_per_frame) {
    return Status::invalid_argument("the mesh needs " + std::to_string(st.per_frame) + " samples a frame at this spacing (at most " +
                                    std::to_string(m.max_samples_per_frame) + "); raise spacing");
  }
  const double fps = dest->options().grid.fps;
  uint32_t object = 0;
  auto produce = [&](const SampleSink& emit) -> Status {
    for (int frame = m.first_frame; frame <= m.last_frame; ++frame) {
      for (size_t f = 0; f < mesh.triangles.size(); ++f) {
        const int n = cuts[f];
        if (n == 0) continue;
        const auto& t = mesh.triangles[f];
        const Eigen::Vector3d a = mesh.vertices[t[0]];
        const Eigen::Vector3d e1 = (mesh.vertices[t[1]] - a) / n, e2 = (mesh.vertices[t[2]] - a) / n;
        // The n^2 sub-triangles: "up" ones at (i, j) with i + j < n, "down" ones with i + j < n - 1.
        for (int i = 0; i < n; ++i) {
          for (int j = 0; i + j < n; ++j) {
            for (int down = 0; down < 2; ++down) {
              if (down && i + j >= n - 1) continue;
              const Eigen::Vector3d corner = a + i * e1 + j * e2;
              const Eigen::Vector3d centroid = down ? Eigen::Vector3d(corner + (2 * e1 + 2 * e2) / 3.0)
                                                    : Eigen::Vector3d(corner + (e1 + e2) / 3.0);
              Hypersurfel h{};
              for (int k = 0; k < 3; ++k) {
                h.position[k] = static_cast<float>(centroid[k]);
                h.t1[k] = static_cast<float>(e1[k]);
                h.t2[k] = static_cast<float>(e2[k]);
                h.colour[k] = colour[k];
              }
              h.t = static_cast<float>(frame / fps);
              h.label = m.label ? m.label : kMediaLabelBase + object;
              derive_normal(&h);  // e1 x e2: outward for counter-clockwise faces
              HV_RETURN_IF_ERROR(emit(h));
            }
          }
        }
      }
    }
    return Status::ok();
  };
  EditStats es;
  HV_RETURN_IF_ERROR(insert_samples(dest, "{\"action\":\"mesh\"}", produce, o, &object, &es));
  st.object = object;
  st.samples = es.written;
  if (stats) *stats = st;
  return Status::ok();
}

}  // namespace hv
