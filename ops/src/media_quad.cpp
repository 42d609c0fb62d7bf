// Media on a quad (ops/media.h): images and video frames as hypersurfels.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "ops/media.h"
#include "ops/src/media_texture.h"
#include "store/model/colour.h"

namespace hv {

bool MediaQuad::from_centre(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
                            const Eigen::Vector3d& up, double width, double height,
                            MediaQuad* out) {
  if (!(width > 0) || !(height > 0) || normal.norm() == 0) return false;
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d u = up - up.dot(n) * n;  // up, in the quad's plane
  if (u.norm() < 1e-6 * up.norm() || up.norm() == 0) return false;
  const Eigen::Vector3d upv = u.normalized();
  const Eigen::Vector3d rightv = upv.cross(n);  // seen from the normal's side: x right, y up
  out->right = rightv * width;
  out->down = -upv * height;
  out->corner = centre - 0.5 * out->right - 0.5 * out->down;
  return true;
}

bool MediaQuad::from_corners(const Eigen::Vector3d c[4], MediaQuad* out) {
  const Eigen::Vector3d right = c[1] - c[0], down = c[3] - c[0];
  const double size = std::max(right.norm(), down.norm());
  if (!(right.cross(down).norm() > 1e-9 * size * size) || size == 0) return false;
  if ((c[2] - (c[0] + right + down)).norm() > 0.01 * size) return false;  // not a parallelogram
  out->corner = c[0];
  out->right = right;
  out->down = down;
  return true;
}

Status insert_media_quad(
    Store* dest, const MediaQuad& quad, const MediaQuadOptions& m,
    const std::function<Status(int frame, std::shared_ptr<const RgbImage>* out)>& frame_image,
    const EditOptions& o, MediaQuadStats* stats) {
  MediaQuadStats st;
  const double spacing = m.spacing_m * dest->options().units_per_metre;
  if (!(spacing > 0)) return Status::invalid_argument("spacing must be positive");
  const Eigen::Matrix3d L =
      o.map.A.topLeftCorner<3, 3>();  // spacing is where the map puts the quad
  st.nu = std::max(1, static_cast<int>(std::lround((L * quad.right).norm() / spacing)));
  st.nv = std::max(1, static_cast<int>(std::lround((L * quad.down).norm() / spacing)));
  if (static_cast<size_t>(st.nu) * st.nv > m.max_samples_per_frame) {
    return Status::invalid_argument("the quad needs " + std::to_string(st.nu) + " x " +
                                    std::to_string(st.nv) +
                                    " samples a frame at this spacing (at most " +
                                    std::to_string(m.max_samples_per_frame) + "); raise spacing");
  }
  if (m.last_frame < m.first_frame || m.first_frame < 0)
    return Status::invalid_argument("the frame range is empty");
  const Eigen::Vector3d t1 = quad.right / st.nu, t2 = quad.down / st.nv;
  const double fps = dest->options().grid.fps;
  uint32_t object =
      0;  // insert_samples makes the object before it calls the producer: the label can name it
  auto produce = [&](const SampleSink& emit) -> Status {
    std::shared_ptr<const RgbImage> shown;  // the image the colours below are of
    std::vector<uint8_t> colours;           // 3 per sample
    for (int f = m.first_frame; f <= m.last_frame; ++f) {
      std::shared_ptr<const RgbImage> img;
      HV_RETURN_IF_ERROR(frame_image(f, &img));
      if (!img || img->width <= 0 || img->height <= 0 ||
          img->rgb.size() != 3 * static_cast<size_t>(img->width) * img->height) {
        return Status::invalid_argument("frame " + std::to_string(f) + ": no image to show");
      }
      if (img != shown) {  // a still is sampled once, a video once per frame it changes
        const std::vector<float> lin = linear_pixels(*img);
        colours.resize(3 * static_cast<size_t>(st.nu) * st.nv);
        const double sx = static_cast<double>(img->width) / st.nu,
                     sy = static_cast<double>(img->height) / st.nv;
        for (int j = 0; j < st.nv; ++j) {
          for (int i = 0; i < st.nu; ++i) {
            const Eigen::Vector3f c =
                box_average(*img, lin, i * sx, (i + 1) * sx, j * sy, (j + 1) * sy);
            for (int k = 0; k < 3; ++k)
              colours[3 * (static_cast<size_t>(j) * st.nu + i) + k] = linear_to_srgb8(c[k]);
          }
        }
        shown = img;
      }
      for (int j = 0; j < st.nv; ++j) {
        for (int i = 0; i < st.nu; ++i) {
          Hypersurfel h{};
          const Eigen::Vector3d p = quad.corner + (i + 0.5) * t1 + (j + 0.5) * t2;
          for (int k = 0; k < 3; ++k) {
            h.position[k] = static_cast<float>(p[k]);
            h.t1[k] = static_cast<float>(t1[k]);
            h.t2[k] = static_cast<float>(t2[k]);
            h.colour[k] = colours[3 * (static_cast<size_t>(j) * st.nu + i) + k];
          }
          h.t = static_cast<float>(f / fps);  // as ingest writes frame times
          h.label = m.label ? m.label : kMediaLabelBase + object;
          h.flags = kFlagNormalFlip;  // right x down points away from the viewer
          if (i == 0 || j == 0 || i == st.nu - 1 || j == st.nv - 1)
            h.flags |= kFlagBoundary;  // matted edge
          derive_normal(&h);
          HV_RETURN_IF_ERROR(emit(h));
        }
      }
    }
    return Status::ok();
  };
  EditStats es;
  HV_RETURN_IF_ERROR(insert_samples(dest, "{\"action\":\"media\"}", produce, o, &object, &es));
  st.object = object;
  st.samples = es.written;
  if (stats) *stats = st;
  return Status::ok();
}

}  // namespace hv
