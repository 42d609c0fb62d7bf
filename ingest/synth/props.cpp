// Procedural compositing media for hv synth --props (ingest/synth/props.h).
#include "ingest/synth/props.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <vector>

#include "store/image/image_file.h"

namespace hv {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

Status write_png(const std::string& path, int w, int h, const std::vector<uint8_t>& rgb) {
  ImageWriteSpec spec;
  spec.width = w;
  spec.height = h;
  spec.channels = 3;
  return write_image_file(path, spec, rgb.data());
}

// A mesh being built: positions, texture coordinates and faces (1-based, as OBJ).
struct ObjBuilder {
  std::vector<Vector3d> v;
  std::vector<Vector2d> vt;
  std::vector<std::array<int, 6>> f;  // v0, vt0, v1, vt1, v2, vt2

  // A grid of rows x cols points from `at(i, j)` with texture coordinates (j / (cols - 1),
  // i / (rows - 1)) scaled into the texture box [u0, u1] x [v0, v1], stitched into
  // triangles facing away from `inside(i, j)` (a point inside the part near that cell).
  void grid(int rows, int cols, const std::function<Vector3d(int, int)>& at,
            const std::function<Vector3d(int, int)>& inside, double u0, double u1, double v0,
            double v1) {
    const int base = static_cast<int>(v.size());
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < cols; ++j) {
        v.push_back(at(i, j));
        vt.emplace_back(u0 + (u1 - u0) * j / (cols - 1), v0 + (v1 - v0) * i / (rows - 1));
      }
    }
    auto id = [&](int i, int j) { return base + i * cols + j + 1; };
    auto tri = [&](int a, int b, int c, const Vector3d& in) {
      const Vector3d &pa = v[a - 1], &pb = v[b - 1], &pc = v[c - 1];
      const Vector3d n = (pb - pa).cross(pc - pa);
      if (n.squaredNorm() < 1e-20) return;  // a pole: no area
      if (n.dot((pa + pb + pc) / 3.0 - in) < 0) std::swap(b, c);
      f.push_back({a, a, b, b, c, c});
    };
    for (int i = 0; i + 1 < rows; ++i) {
      for (int j = 0; j + 1 < cols; ++j) {
        const Vector3d in = inside(i, j);
        tri(id(i, j), id(i, j + 1), id(i + 1, j + 1), in);
        tri(id(i, j), id(i + 1, j + 1), id(i + 1, j), in);
      }
    }
  }

  // A tube of radius radius(s) around the curve centre(s), s in [0, 1].
  void tube(const std::function<Vector3d(double)>& centre,
            const std::function<double(double)>& radius, int along, int around, double u0,
            double u1, double v0, double v1) {
    auto frame = [&](double s, Vector3d* n, Vector3d* b) {
      const Vector3d t =
          (centre(std::min(1.0, s + 1e-3)) - centre(std::max(0.0, s - 1e-3))).normalized();
      *n = t.cross(Vector3d::UnitZ()).normalized();
      if (n->squaredNorm() < 0.5) *n = t.cross(Vector3d::UnitX()).normalized();
      *b = t.cross(*n);
    };
    grid(
        along, around + 1,
        [&](int i, int j) {
          const double s = static_cast<double>(i) / (along - 1), a = 2 * M_PI * j / around;
          Vector3d n, b;
          frame(s, &n, &b);
          return Vector3d(centre(s) + radius(s) * (std::cos(a) * n + std::sin(a) * b));
        },
        [&](int i, int) { return centre((i + 0.5) / (along - 1)); }, u0, u1, v0, v1);
  }

  Status write(const std::string& obj, const std::string& mtl_name,
               const std::string& texture_name) const {
    std::ofstream out(obj);
    out << "# hv synth --props: a procedural teapot\nmtllib " << mtl_name << "\nusemtl porcelain\n";
    char line[128];
    for (const Vector3d& p : v) {
      std::snprintf(line, sizeof(line), "v %.6f %.6f %.6f\n", p.x(), p.y(), p.z());
      out << line;
    }
    for (const Vector2d& t : vt) {
      std::snprintf(line, sizeof(line), "vt %.6f %.6f\n", t.x(), t.y());
      out << line;
    }
    for (const auto& t : f)
      out << "f " << t[0] << '/' << t[1] << ' ' << t[2] << '/' << t[3] << ' ' << t[4] << '/' << t[5]
          << '\n';
    const std::string mtl = (std::filesystem::path(obj).parent_path() / mtl_name).string();
    std::ofstream m(mtl);
    m << "newmtl porcelain\nKd 1 1 1\nmap_Kd " << texture_name << '\n';
    if (!out || !m) return Status::io_error(obj + ": cannot write the teapot");
    return Status::ok();
  }
};

// Body and lid as one closed profile (radius, height) from the bottom centre to the knob.
const Vector2d kProfile[] = {{0.00, 0.00}, {0.36, 0.00}, {0.46, 0.06}, {0.52, 0.20}, {0.53, 0.34},
                             {0.48, 0.50}, {0.38, 0.61}, {0.30, 0.64}, {0.27, 0.70}, {0.16, 0.76},
                             {0.06, 0.79}, {0.07, 0.84}, {0.04, 0.88}, {0.00, 0.89}};

Status write_teapot(const std::string& dir, std::string* path) {
  ObjBuilder b;
  const int n = static_cast<int>(std::size(kProfile)), around = 48;
  // The body: u around (texture's left 3/4), v up the profile.
  b.grid(
      n, around + 1,
      [&](int i, int j) {
        const double a = 2 * M_PI * j / around;
        return Vector3d(kProfile[i].x() * std::cos(a), kProfile[i].y(),
                        -kProfile[i].x() * std::sin(a));
      },
      [](int, int) { return Vector3d(0, 0.45, 0); }, 0.0, 0.75, 0.0,
      1.0);  // the profile is star-shaped about it
  // The spout: from inside the body on +x, up and out.
  b.tube([](double s) { return Vector3d(0.35 + 0.45 * s, 0.18 + 0.42 * s * s + 0.1 * s, 0); },
         [](double s) { return 0.11 - 0.06 * s; }, 12, 16, 0.75, 1.0, 0.0, 0.5);
  // The handle: a half ring on -x.
  b.tube(
      [](double s) {
        const double a = M_PI * (0.5 + s);  // top to bottom round the back
        return Vector3d(-0.50 + 0.22 * std::cos(a) * 1.1, 0.34 + 0.22 * std::sin(a), 0);
      },
      [](double) { return 0.04; }, 16, 12, 0.75, 1.0, 0.5, 1.0);
  *path = dir + "/teapot.obj";
  HV_RETURN_IF_ERROR(b.write(*path, "teapot.mtl", "teapot.png"));
  // The texture: white porcelain with blue bands and a ring of blue dots (the body), a
  // plain blue for spout and handle.
  const int w = 256, h = 128;
  std::vector<uint8_t> rgb(3 * w * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double u = (x + 0.5) / w, v = 1 - (y + 0.5) / h;
      bool blue = false;
      if (u < 0.75) {
        const double uu = u / 0.75;
        blue = std::abs(v - 0.22) < 0.03 || std::abs(v - 0.62) < 0.03 || v > 0.9;
        const double du = std::fmod(uu * 12, 1.0) - 0.5, dv = (v - 0.42) * 6;
        if (du * du + dv * dv < 0.12) blue = true;
      } else {
        blue = true;
      }
      uint8_t* p = &rgb[3 * (static_cast<size_t>(y) * w + x)];
      p[0] = blue ? 30 : 235;
      p[1] = blue ? 60 : 232;
      p[2] = blue ? 160 : 222;
    }
  }
  return write_png(dir + "/teapot.png", w, h, rgb);
}

// The poster: a warm sunset of bands and a sun disc.
Status write_poster(const std::string& path) {
  const int w = 320, h = 240;
  std::vector<uint8_t> rgb(3 * w * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double fy = static_cast<double>(y) / h;
      const double dx = x - 0.62 * w, dy = y - 0.55 * h;
      const bool sun = dx * dx + dy * dy < 0.02 * w * w;
      const bool sea = fy > 0.66;
      uint8_t* p = &rgb[3 * (static_cast<size_t>(y) * w + x)];
      if (sun && !sea) {
        p[0] = 255, p[1] = 220, p[2] = 90;
      } else if (sea) {
        const bool glint = std::abs(dx) < 0.06 * w * (1 - (fy - 0.66) * 2) && (y / 4) % 2 == 0;
        p[0] = glint ? 240 : 20, p[1] = glint ? 180 : 50,
        p[2] = glint ? 80 : static_cast<uint8_t>(90 + 80 * fy);
      } else {
        p[0] = static_cast<uint8_t>(250 - 60 * fy), p[1] = static_cast<uint8_t>(120 + 80 * fy),
        p[2] = static_cast<uint8_t>(60 + 120 * fy);
      }
    }
  }
  return write_png(path, w, h, rgb);
}

// The clip: a ball bouncing across a blue screen, one frame each 1/25 s.
Status write_clip(const std::string& dir, int frames) {
  const int w = 192, h = 108;
  for (int f = 0; f < frames; ++f) {
    std::vector<uint8_t> rgb(3 * w * h);
    const double t = static_cast<double>(f) / frames;
    const double cx = 20 + (w - 40) * t, cy = h - 20 - (h - 40) * std::abs(std::sin(3 * M_PI * t));
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        uint8_t* p = &rgb[3 * (static_cast<size_t>(y) * w + x)];
        const bool ball = (x - cx) * (x - cx) + (y - cy) * (y - cy) < 14 * 14;
        p[0] = ball ? 250 : 20, p[1] = ball ? 240 : static_cast<uint8_t>(70 + y),
        p[2] = ball ? 60 : 200;
      }
    }
    char name[64];
    std::snprintf(name, sizeof(name), "/frame-%04d.png", f);
    HV_RETURN_IF_ERROR(write_png(dir + name, w, h, rgb));
  }
  return Status::ok();
}

}  // namespace

Status write_synth_props(const std::string& dir, SynthProps* out) {
  std::error_code ec;
  std::filesystem::create_directories(dir + "/clip", ec);
  if (ec) return Status::io_error(dir + ": cannot create (" + ec.message() + ")");
  SynthProps p;
  HV_RETURN_IF_ERROR(write_teapot(dir, &p.teapot));
  p.poster = dir + "/poster.png";
  HV_RETURN_IF_ERROR(write_poster(p.poster));
  p.clip_frames = 50;
  p.clip = dir + "/clip/frame-{frame:04}.png";
  HV_RETURN_IF_ERROR(write_clip(dir + "/clip", p.clip_frames));
  if (out) *out = p;
  return Status::ok();
}

}  // namespace hv
