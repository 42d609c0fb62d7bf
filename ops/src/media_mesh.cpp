// Meshes as point samples (ops/media.h, insert_media_mesh).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "ops/media.h"
#include "ops/src/media_texture.h"
#include "store/model/colour.h"

namespace hv {

namespace {

// The texture's mean colour over the sub-triangle with texture coordinates a, b, c: the
// box of its corners pulled halfway to its centroid (about its own area), after moving
// the centroid into [0, 1) (the texture repeats).
std::array<uint8_t, 3> texel(const RgbImage& tex, const std::vector<float>& lin, Eigen::Vector2d a,
                             Eigen::Vector2d b, Eigen::Vector2d c) {
  const Eigen::Vector2d centre = (a + b + c) / 3.0;
  const Eigen::Vector2d shift(std::floor(centre.x()), std::floor(centre.y()));
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const Eigen::Vector2d& p : {a, b, c}) {
    const Eigen::Vector2d q = 0.5 * (p + centre) - shift;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  // v runs up from the image's bottom row; pixel rows run down from its top.
  const Eigen::Vector3f v = box_average(tex, lin, lo.x() * tex.width, hi.x() * tex.width,
                                        (1 - hi.y()) * tex.height, (1 - lo.y()) * tex.height);
  return {linear_to_srgb8(v[0]), linear_to_srgb8(v[1]), linear_to_srgb8(v[2])};
}

}  // namespace

Status insert_media_mesh(Store* dest, const TriangleMesh& mesh, const uint8_t colour[3],
                         const RgbImage* texture, const MediaQuadOptions& m, const EditOptions& o,
                         MediaMeshStats* stats) {
  MediaMeshStats st;
  if (texture && mesh.uv.size() != mesh.triangles.size()) {
    return Status::invalid_argument(
        "a texture is given but the mesh has no texture coordinates on every face");
  }
  if (texture &&
      (texture->width <= 0 || texture->height <= 0 ||
       texture->rgb.size() != 3 * static_cast<size_t>(texture->width) * texture->height)) {
    return Status::invalid_argument("the texture has no pixels");
  }
  const double spacing = m.spacing_m * dest->options().units_per_metre;
  if (!(spacing > 0)) return Status::invalid_argument("spacing must be positive");
  if (m.last_frame < m.first_frame || m.first_frame < 0)
    return Status::invalid_argument("the frame range is empty");
  // Per triangle: its subdivision, so the sample count is known before anything is written.
  // Edge lengths are taken where the map puts them (spacing is the placed object's).
  const Eigen::Matrix3d L = o.map.A.topLeftCorner<3, 3>();
  std::vector<int> cuts(mesh.triangles.size(), 0);
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]],
                          &c = mesh.vertices[t[2]];
    if ((b - a).cross(c - a).norm() == 0) continue;  // degenerate: no area, no samples
    const double longest =
        std::max({(L * (b - a)).norm(), (L * (c - b)).norm(), (L * (a - c)).norm()});
    // Sub-triangle edges up to 1.5 spacing: about one sample per spacing^2 of surface
    // (an equilateral one of edge 1.5 s has area 0.97 s^2); each splat covers its own.
    cuts[f] = std::max(1, static_cast<int>(std::ceil(longest / (1.5 * spacing))));
    st.per_frame += static_cast<uint64_t>(cuts[f]) * cuts[f];
  }
  if (st.per_frame > m.max_samples_per_frame) {
    return Status::invalid_argument("the mesh needs " + std::to_string(st.per_frame) +
                                    " samples a frame at this spacing (at most " +
                                    std::to_string(m.max_samples_per_frame) + "); raise spacing");
  }
  // The samples' colours, the same on every frame: one pass before anything is written.
  std::vector<std::array<uint8_t, 3>> colours;
  if (texture) {
    const std::vector<float> lin = linear_pixels(*texture);
    colours.reserve(st.per_frame);
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
      const int n = cuts[f];
      const auto& uv = mesh.uv[f];
      const Eigen::Vector2d d1 = (uv[1] - uv[0]) / n, d2 = (uv[2] - uv[0]) / n;
      for (int i = 0; i < n; ++i) {
        for (int j = 0; i + j < n; ++j) {
          const Eigen::Vector2d c = uv[0] + i * d1 + j * d2;
          colours.push_back(texel(*texture, lin, c, c + d1, c + d2));  // the "up" one
          if (i + j < n - 1)
            colours.push_back(texel(*texture, lin, c + d1, c + d1 + d2, c + d2));  // the "down" one
        }
      }
    }
  }
  const double fps = dest->options().grid.fps;
  uint32_t object =
      0;  // insert_samples makes the object before it calls the producer: the label can name it
  auto produce = [&](const SampleSink& emit) -> Status {
    for (int frame = m.first_frame; frame <= m.last_frame; ++frame) {
      size_t sample = 0;
      for (size_t f = 0; f < mesh.triangles.size(); ++f) {
        const int n = cuts[f];
        if (n == 0) continue;
        const auto& t = mesh.triangles[f];
        const Eigen::Vector3d a = mesh.vertices[t[0]];
        const Eigen::Vector3d e1 = (mesh.vertices[t[1]] - a) / n,
                              e2 = (mesh.vertices[t[2]] - a) / n;
        // The n^2 sub-triangles: "up" ones at (i, j) with i + j < n, "down" ones with i + j < n
        // - 1.
        for (int i = 0; i < n; ++i) {
          for (int j = 0; i + j < n; ++j) {
            for (int down = 0; down < 2; ++down) {
              if (down && i + j >= n - 1) continue;
              const Eigen::Vector3d corner = a + i * e1 + j * e2;
              const Eigen::Vector3d centroid =
                  down ? Eigen::Vector3d(corner + (2 * e1 + 2 * e2) / 3.0)
                       : Eigen::Vector3d(corner + (e1 + e2) / 3.0);
              Hypersurfel h{};
              for (int k = 0; k < 3; ++k) {
                h.position[k] = static_cast<float>(centroid[k]);
                h.t1[k] = static_cast<float>(e1[k]);
                h.t2[k] = static_cast<float>(e2[k]);
                h.colour[k] = texture ? colours[sample][k] : colour[k];
              }
              h.t = static_cast<float>(frame / fps);
              h.label = m.label ? m.label : kMediaLabelBase + object;
              derive_normal(&h);  // e1 x e2: outward for counter-clockwise faces
              ++sample;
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
