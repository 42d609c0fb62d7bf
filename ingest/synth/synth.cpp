// The synthetic capture: a small ray caster over analytic primitives.
#include "ingest/synth/synth.h"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <sys/stat.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>

#include "store/image/image_file.h"

namespace hv {
namespace {

using Eigen::Vector3d;

// Shared palette: figure and room draw from the same colours (linear RGB albedo).
const Vector3d kBeige(0.62, 0.48, 0.33);
const Vector3d kBlueGrey(0.30, 0.34, 0.42);
const Vector3d kBrown(0.34, 0.21, 0.12);
const Vector3d kPale(0.70, 0.68, 0.62);
const Vector3d kDark(0.12, 0.12, 0.14);

uint64_t mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
double uniform(uint64_t h) { return (h >> 11) * (1.0 / 9007199254740992.0); }
// Standard normal from two hashes (Box-Muller).
double gaussian(uint64_t h) {
  const double u1 = std::max(uniform(mix(h)), 1e-300), u2 = uniform(mix(h ^ 0xABCDEFull));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}
// Smooth value noise in [0,1] for grain.
double grain(double x, double y, uint64_t salt) {
  const double fx = std::floor(x), fy = std::floor(y);
  auto v = [&](double a, double b) {
    return uniform(mix(static_cast<uint64_t>(static_cast<int64_t>(a) * 73856093) ^
                       static_cast<uint64_t>(static_cast<int64_t>(b) * 19349663) ^ salt));
  };
  const double tx = x - fx, ty = y - fy;
  const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
  return (v(fx, fy) * (1 - sx) + v(fx + 1, fy) * sx) * (1 - sy) +
         (v(fx, fy + 1) * (1 - sx) + v(fx + 1, fy + 1) * sx) * sy;
}

struct Hit {
  double t = INFINITY;
  Vector3d n;
  Vector3d albedo;
  uint32_t id = kSynthNone;
};

bool sphere(const Vector3d& o, const Vector3d& d, const Vector3d& c, double r, double* t) {
  const Vector3d oc = o - c;
  const double b = oc.dot(d), cc = oc.squaredNorm() - r * r, h = b * b - cc;
  if (h < 0) return false;
  const double s = -b - std::sqrt(h);
  if (s <= 1e-6) return false;
  *t = s;
  return true;
}

// Capsule a-b of radius r (ray-capsule after I. Quilez).
bool capsule(const Vector3d& o, const Vector3d& d, const Vector3d& a, const Vector3d& b, double r,
             double* t) {
  const Vector3d ba = b - a, oa = o - a;
  const double baba = ba.dot(ba), bard = ba.dot(d), baoa = ba.dot(oa), rdoa = d.dot(oa),
               oaoa = oa.dot(oa);
  const double A = baba - bard * bard, B = baba * rdoa - baoa * bard,
               C = baba * oaoa - baoa * baoa - r * r * baba;
  double h = B * B - A * C;
  if (h >= 0 && A > 1e-12) {
    const double s = (-B - std::sqrt(h)) / A;
    const double y = baoa + s * bard;
    if (y > 0 && y < baba && s > 1e-6) {
      *t = s;
      return true;
    }
    const Vector3d oc = y <= 0 ? oa : Vector3d(o - b);
    const double b2 = d.dot(oc), c2 = oc.dot(oc) - r * r;
    h = b2 * b2 - c2;
    if (h > 0) {
      const double s2 = -b2 - std::sqrt(h);
      if (s2 > 1e-6) {
        *t = s2;
        return true;
      }
    }
  }
  return false;
}

bool box(const Vector3d& o, const Vector3d& d, const Vector3d& lo, const Vector3d& hi, double* t,
         Vector3d* n) {
  double t0 = -INFINITY, t1 = INFINITY;
  int axis = 0;
  double sign = 1;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-15) {
      if (o[i] < lo[i] || o[i] > hi[i]) return false;
      continue;
    }
    double a = (lo[i] - o[i]) / d[i], b = (hi[i] - o[i]) / d[i];
    double s = -1;
    if (a > b) {
      std::swap(a, b);
      s = 1;
    }
    if (a > t0) {
      t0 = a;
      axis = i;
      sign = s;
    }
    t1 = std::min(t1, b);
  }
  if (t0 > t1 || t0 <= 1e-6) return false;
  *t = t0;
  *n = Vector3d::Zero();
  (*n)[axis] = sign;
  return true;
}

// The figure's pose at time t: 10 capsules (torso, arms, legs) and a head sphere.
struct Figure {
  Vector3d a[10], b[10];
  double r[10];
  Vector3d head;
  double head_r;
  Vector3d root;
};

Figure figure_at(double time) {
  Figure f;
  const double w = 2.0 * M_PI * 0.9;  // stride frequency, Hz
  const double ph = w * time;
  // Walks left to right across the room, swaying.
  f.root = Vector3d(-1.1 + 0.55 * time, 0.0, -0.6 + 0.15 * std::sin(0.7 * time));
  const Vector3d hip = f.root + Vector3d(0, 0.92 + 0.03 * std::sin(2 * ph), 0);
  const Vector3d neck = hip + Vector3d(0.04 * std::sin(ph), 0.55, 0);
  int k = 0;
  f.a[k] = hip;
  f.b[k] = neck;
  f.r[k] = 0.16;
  ++k;  // torso
  for (int side = -1; side <= 1; side += 2) {
    const double swing = 0.55 * std::sin(ph + (side > 0 ? 0 : M_PI));
    const Vector3d shoulder = neck + Vector3d(0.2 * side, -0.05, 0);
    const Vector3d elbow =
        shoulder + Vector3d(0.03 * side, -0.3 * std::cos(swing), 0.3 * std::sin(swing));
    const double bend = 0.4 + 0.35 * std::sin(ph + 1.0 + (side > 0 ? 0 : M_PI));
    const Vector3d wrist =
        elbow + Vector3d(0.0, -0.27 * std::cos(swing + bend), 0.27 * std::sin(swing + bend));
    f.a[k] = shoulder;
    f.b[k] = elbow;
    f.r[k] = 0.055;
    ++k;
    f.a[k] = elbow;
    f.b[k] = wrist;
    f.r[k] = 0.045;
    ++k;
    const double leg = 0.45 * std::sin(ph + (side > 0 ? M_PI : 0));
    const Vector3d h2 = hip + Vector3d(0.1 * side, 0, 0);
    const Vector3d knee = h2 + Vector3d(0, -0.45 * std::cos(leg), 0.45 * std::sin(leg));
    const double kb = std::max(0.0, 0.6 * std::sin(ph + 0.8 + (side > 0 ? M_PI : 0)));
    const Vector3d ankle =
        knee + Vector3d(0, -0.42 * std::cos(leg - kb), 0.42 * std::sin(leg - kb));
    f.a[k] = h2;
    f.b[k] = knee;
    f.r[k] = 0.075;
    ++k;
    f.a[k] = knee;
    f.b[k] = ankle;
    f.r[k] = 0.06;
    ++k;
  }
  f.a[k] = neck;
  f.b[k] = neck + Vector3d(0, 0.06, 0);
  f.r[k] = 0.05;
  ++k;  // neck
  f.head = neck + Vector3d(0, 0.2, 0);
  f.head_r = 0.12;
  return f;
}

Vector3d figure_albedo(int part, const Vector3d& p, const Figure& f) {
  if (part < 0) return kBeige * (0.9 + 0.1 * grain(p.x() * 40, p.y() * 40, 7));  // head
  const Vector3d ba = f.b[part] - f.a[part];
  const double h = std::clamp((p - f.a[part]).dot(ba) / ba.squaredNorm(), 0.0, 1.0);
  if (part == 0) {  // shirt: horizontal stripes in the wall's colours
    return (static_cast<int>(std::floor(p.y() * 14)) % 2) ? kBlueGrey : kPale;
  }
  if (part == 1 || part == 2 || part == 5 || part == 6) {  // arms: sleeves then skin
    return (part == 1 || part == 5) ? kBlueGrey : (h > 0.75 ? kBeige : kBlueGrey);
  }
  if (part == 9) return kBeige;
  // legs: trousers in the floor's browns, with a seam stripe
  return (std::fmod(h * 5.0, 1.0) < 0.12) ? kBeige : kBrown;
}

// The lounge (SynthScene::kLounge): a sofa, a potted plant and a ball rolling across the
// floor, in other colours; no figure (content is pasted into it from the room).
void trace_lounge(double time, const Vector3d& o, const Vector3d& d, Hit* hit) {
  double t;
  Vector3d n;
  auto take = [&](const Vector3d& normal, const Vector3d& albedo, uint32_t id) {
    hit->t = t;
    hit->n = normal;
    hit->albedo = albedo;
    hit->id = id;
  };
  const Vector3d kGreen(0.15, 0.30, 0.22), kLeaf(0.12, 0.35, 0.10), kTerracotta(0.50, 0.24, 0.15);
  const Vector3d sofa[4][2] = {{{-1.6, 0.0, -2.4}, {0.2, 0.45, -1.6}},     // seat
                               {{-1.6, 0.45, -2.4}, {0.2, 0.95, -2.15}},   // back
                               {{-1.6, 0.45, -2.15}, {-1.4, 0.65, -1.6}},  // arms
                               {{0.0, 0.45, -2.15}, {0.2, 0.65, -1.6}}};
  for (const auto& b : sofa) {
    if (box(o, d, b[0], b[1], &t, &n) && t < hit->t) {
      const Vector3d p = o + t * d;
      take(n, kGreen * (0.8 + 0.4 * grain(p.x() * 9 + p.z() * 5, p.y() * 9, 21)), kSynthSofa);
    }
  }
  if (box(o, d, Vector3d(1.4, 0, -2.3), Vector3d(1.8, 0.4, -1.9), &t, &n) && t < hit->t)
    take(n, kTerracotta, kSynthPlant);
  const Vector3d leaves(1.6, 0.85, -2.1);
  if (sphere(o, d, leaves, 0.4, &t) && t < hit->t) {
    const Vector3d p = o + t * d;
    take((p - leaves).normalized(),
         kLeaf * (0.6 + 0.8 * grain(p.x() * 14, p.y() * 14 + p.z() * 7, 23)), kSynthPlant);
  }
  // The ball rolls along +x at 0.8 m/s without slipping: its halves turn with it.
  const double r = 0.2;
  const Vector3d bc(-1.0 + 0.8 * time, r, -0.8);
  if (sphere(o, d, bc, r, &t) && t < hit->t) {
    const Vector3d p = o + t * d;
    const Vector3d q =
        Eigen::AngleAxisd(0.8 * time / r, Vector3d::UnitZ()) * (p - bc);  // back to its pose at 0
    take((p - bc).normalized(), q.x() > 0 ? kPale : kTerracotta, kSynthRoller);
  }
}

void trace(SynthScene scene, double time, const Vector3d& o, const Vector3d& d, Hit* hit) {
  double t;
  Vector3d n;
  const bool lounge = scene == SynthScene::kLounge;
  // Floor y = 0: planks along x in the palette's browns and beiges.
  if (d.y() < -1e-9) {
    t = -o.y() / d.y();
    const Vector3d p = o + t * d;
    if (t > 1e-6 && t < hit->t && std::abs(p.x()) <= 3.5 && p.z() >= -3.0 && p.z() <= 6.0) {
      hit->t = t;
      hit->n = Vector3d(0, 1, 0);
      const int plank = static_cast<int>(std::floor(p.z() / 0.22));
      const Vector3d base =
          lounge             ? (plank % 2 ? Vector3d(0.40, 0.38, 0.34) : Vector3d(0.28, 0.27, 0.25))
          : (plank % 3 == 0) ? kBrown
                             : (plank % 3 == 1 ? kBeige : Vector3d(0.5 * (kBeige + kBrown)));
      hit->albedo = base * (0.8 + 0.35 * grain(p.x() * 6, p.z() * 30, 11));
      hit->id = kSynthFloor;
    }
  }
  // Walls: back z = -3, sides x = +-3.5, height 3 m; blue-grey with pale stripes.
  struct Wall {
    int axis;
    double at;
  } walls[] = {{2, -3.0}, {0, -3.5}, {0, 3.5}};
  for (const Wall& w : walls) {
    if (std::abs(d[w.axis]) < 1e-9) continue;
    t = (w.at - o[w.axis]) / d[w.axis];
    if (t <= 1e-6 || t >= hit->t) continue;
    const Vector3d p = o + t * d;
    if (p.y() < 0 || p.y() > 3.0) continue;
    if (w.axis == 2 && std::abs(p.x()) > 3.5) continue;
    if (w.axis == 0 && (p.z() < -3.0 || p.z() > 6.0)) continue;
    hit->t = t;
    hit->n = Vector3d::Zero();
    hit->n[w.axis] = d[w.axis] > 0 ? -1 : 1;
    const double s = w.axis == 2 ? p.x() : p.z();
    const bool stripe = std::fmod(std::abs(s) + 10.0, 0.6) < 0.12;
    const Vector3d wall =
        lounge ? Vector3d(0.55, 0.30, 0.20) : kBlueGrey;  // the lounge: terracotta, cream
    const Vector3d line = lounge ? Vector3d(0.72, 0.66, 0.52) : kPale;
    hit->albedo = (stripe ? line : wall) * (0.9 + 0.2 * grain(s * 10, p.y() * 10, 13));
    hit->id = kSynthWalls;
  }
  if (lounge) {
    trace_lounge(time, o, d, hit);
    return;
  }
  // Table: top slab and four legs, brown wood.
  const Vector3d tlo(-2.3, 0.70, -2.4), thi(-1.1, 0.76, -1.6);
  if (box(o, d, tlo, thi, &t, &n) && t < hit->t) {
    hit->t = t;
    hit->n = n;
    hit->albedo = kBrown * (0.85 + 0.3 * grain(o.x() + t * d.x() * 20, o.z() + t * d.z() * 3, 17));
    hit->id = kSynthTable;
  }
  for (int i = 0; i < 4; ++i) {
    const double x = i % 2 ? -1.2 : -2.2, z = i / 2 ? -1.7 : -2.3;
    if (box(o, d, Vector3d(x - 0.04, 0, z - 0.04), Vector3d(x + 0.04, 0.7, z + 0.04), &t, &n) &&
        t < hit->t) {
      hit->t = t;
      hit->n = n;
      hit->albedo = kBrown;
      hit->id = kSynthTable;
    }
  }
  // Ball resting on the floor: beige and dark halves.
  const Vector3d bc(1.5, 0.35, -1.4);
  if (sphere(o, d, bc, 0.35, &t) && t < hit->t) {
    const Vector3d p = o + t * d;
    hit->t = t;
    hit->n = (p - bc).normalized();
    hit->albedo = (p.x() - bc.x()) * 0.7 + (p.y() - bc.y()) > 0 ? kBeige : kDark;
    hit->id = kSynthBall;
  }
  // The figure.
  const Figure f = figure_at(time);
  int part = -2;
  for (int i = 0; i < 10; ++i) {
    if (capsule(o, d, f.a[i], f.b[i], f.r[i], &t) && t < hit->t) {
      hit->t = t;
      part = i;
    }
  }
  if (sphere(o, d, f.head, f.head_r, &t) && t < hit->t) {
    hit->t = t;
    part = -1;
  }
  if (part != -2) {
    const Vector3d p = o + hit->t * d;
    if (part == -1) {
      hit->n = (p - f.head).normalized();
    } else {
      const Vector3d ba = f.b[part] - f.a[part];
      const double h = std::clamp((p - f.a[part]).dot(ba) / ba.squaredNorm(), 0.0, 1.0);
      hit->n = (p - (f.a[part] + h * ba)).normalized();
    }
    hit->albedo = figure_albedo(part, p, f);
    hit->id = kSynthFigure;
  }
}

uint8_t to_srgb8(double linear) {
  const double v = std::clamp(linear, 0.0, 1.0);
  const double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
  return static_cast<uint8_t>(std::lround(s * 255.0));
}

// The rig's camera at arc position `pos` (0 .. cameras - 1; between two integers, a view
// midway along the arc), `raise` metres higher and `dolly` of the way to the target.
Camera rig_camera(const SynthOptions& o, double pos, const std::string& name, double raise = 0,
                  double dolly = 0) {
  Camera cam;
  cam.name = name;
  cam.width = o.width;
  cam.height = o.height;
  const double f = 0.9 * o.width;
  cam.K << f, 0, (o.width - 1) / 2.0, 0, f, (o.height - 1) / 2.0, 0, 0, 1;
  const double a =
      o.cameras == 1 ? 0.0 : (-o.arc_deg / 2 + o.arc_deg * pos / (o.cameras - 1)) * M_PI / 180.0;
  const Vector3d target(0.0, 0.9, -0.9);
  const Vector3d centre =
      target + (1 - dolly) * Vector3d(3.6 * std::sin(a), 0.8 + raise, 3.6 * std::cos(a));
  const Vector3d fwd = (target - centre).normalized();
  const Vector3d right = fwd.cross(Vector3d(0, 1, 0)).normalized();
  const Vector3d down = fwd.cross(right);
  cam.R.row(0) = right;
  cam.R.row(1) = down;
  cam.R.row(2) = fwd;
  cam.t = -cam.R * centre;
  return cam;
}

Camera make_camera(const SynthOptions& o, int index) {
  return rig_camera(o, index, "cam" + std::to_string(index));
}

// The truth views of one kind (synth.h, SynthOptions::truth_views); false for an unknown kind.
bool truth_cameras(const SynthOptions& o, const std::string& kind, std::vector<Camera>* out) {
  const double middle = (o.cameras - 1) / 2.0;
  if (kind == "midway") {
    for (int i = 0; i + 1 < o.cameras; ++i) {
      out->push_back(rig_camera(o, i + 0.5, "mid" + std::to_string(i) + std::to_string(i + 1)));
    }
  } else if (kind == "above") {
    out->push_back(rig_camera(o, middle, "above", 1.6));
  } else if (kind == "dolly") {
    out->push_back(rig_camera(o, middle, "dolly", 0, 0.4));
  } else {
    return false;
  }
  return true;
}

Status write_image(const std::string& path, int w, int h, int ch, PixelType type, const void* data,
                   const char* channel_name) {
  ImageWriteSpec spec;
  spec.width = w;
  spec.height = h;
  spec.channels = ch;
  spec.type = type;
  if (channel_name) spec.channel_names = {channel_name};
  spec.zip = type == PixelType::kFloat;
  // A fixed capture date: otherwise the EXR writer stamps the wall clock into the header
  // and the same seed would not give the same bytes.
  spec.date_time = "2000:01:01 00:00:00";
  return write_image_file(path, spec, data);
}

// MSR's 8-bit inverse depth: d = 255 (1/z - 1/far) / (1/near - 1/far), rounded and
// clamped; no depth (0) is the far plane.
std::vector<uint8_t> inverse_depth_8bit(const std::vector<float>& depth, double near, double far) {
  std::vector<uint8_t> out(depth.size());
  for (size_t i = 0; i < depth.size(); ++i) {
    const double z = depth[i] > 0 ? depth[i] : far;
    const double d = 255.0 * (1.0 / z - 1.0 / far) / (1.0 / near - 1.0 / far);
    out[i] = static_cast<uint8_t>(std::clamp(std::lround(d), 0L, 255L));
  }
  return out;
}

// Mixed pixels at depth edges: a share of the pixels with a 4-neighbour more than 10 %
// farther take a depth between theirs and that neighbour's.
void add_flying_pixels(const SynthOptions& o, uint64_t seed, std::vector<float>* depth) {
  const std::vector<float> d = *depth;
  const int w = o.width, h = o.height;
  for (int row = 0; row < h; ++row) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(row) * w + u;
      if (!(d[i] > 0)) continue;
      float far = 0;
      for (const auto& [du, dr] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int nu = u + du, nr = row + dr;
        if (nu < 0 || nu >= w || nr < 0 || nr >= h) continue;
        const float z = d[static_cast<size_t>(nr) * w + nu];
        if (z > 1.1f * d[i]) far = std::max(far, z);
      }
      const uint64_t hash = mix(seed ^ i);
      if (far > 0 && uniform(hash) < o.flying_pixels) {
        (*depth)[i] = static_cast<float>(d[i] + (far - d[i]) * (0.15 + 0.7 * uniform(mix(hash))));
      }
    }
  }
}

// One image set of camera `cam_i` (-1: a truth view: no noise, no holes, float depth,
// exposure 1) at `frame`, into `base`/colour-NNNN.png, depth-NNNN.exr (or .png) and
// ids-NNNN.png.
Status render_view(const SynthOptions& o, const Camera& cam, int cam_i, int frame,
                   const std::string& base) {
  const bool truth = cam_i < 0;
  const bool eight_bit = !truth && (o.depth_8bit_near > 0 || o.depth_8bit_far > 0);
  const Vector3d light = Vector3d(0.4, 1.0, 0.6).normalized();
  const double time = frame / o.fps;
  const Vector3d centre = cam.centre();
  const Eigen::Matrix3d c_inv = cam.R.transpose() * cam.K.inverse();
  const size_t n = static_cast<size_t>(o.width) * o.height;
  std::vector<uint8_t> rgb(n * 3), ids(n);
  std::vector<float> depth(n);
  const double exposure = truth || o.cameras < 2
                              ? 1.0
                              : 1.0 + o.exposure_spread * (2.0 * cam_i / (o.cameras - 1) - 1.0);
  const double colour_noise = truth ? 0.0 : o.colour_noise;
  const int ss = std::max(1, o.supersample);
  for (int row = 0; row < o.height; ++row) {
    for (int u = 0; u < o.width; ++u) {
      const size_t i = static_cast<size_t>(row) * o.width + u;
      const uint64_t h = mix(o.seed ^ mix(static_cast<uint64_t>(cam_i) << 40 ^
                                          static_cast<uint64_t>(frame) << 24 ^ i));
      const Vector3d dir = (c_inv * Vector3d(u, row, 1.0)).normalized();
      Hit hit;
      trace(o.scene, time, centre, dir, &hit);
      // Colour: the centre ray's, or the mean over an ss x ss grid of rays across the
      // pixel (a sensor integrates light over its area; nothing hit counts as black).
      Vector3d lin = Vector3d::Zero();
      if (ss > 1) {
        for (int sy = 0; sy < ss; ++sy) {
          for (int sx = 0; sx < ss; ++sx) {
            const Vector3d at(u - 0.5 + (sx + 0.5) / ss, row - 0.5 + (sy + 0.5) / ss, 1.0);
            Hit sub;
            trace(o.scene, time, centre, (c_inv * at).normalized(), &sub);
            if (sub.id != kSynthNone)
              lin += sub.albedo * (0.35 + 0.65 * std::max(0.0, sub.n.dot(light)));
          }
        }
        lin /= ss * ss;
      }
      if (hit.id == kSynthNone) {
        depth[i] = 0;
        if (ss > 1) {
          for (int k = 0; k < 3; ++k) rgb[3 * i + k] = to_srgb8(exposure * lin[k]);
        }
        continue;
      }
      const double shade = 0.35 + 0.65 * std::max(0.0, hit.n.dot(light));
      for (int k = 0; k < 3; ++k) {
        const double noise = colour_noise * gaussian(h + 1 + k) / 255.0;
        const double l = ss > 1 ? exposure * lin[k] : exposure * hit.albedo[k] * shade;
        rgb[3 * i + k] = to_srgb8(l + noise);
      }
      ids[i] = static_cast<uint8_t>(hit.id);
      double z = hit.t * dir.dot(cam.R.row(2).transpose());  // camera z
      if (!truth) z += o.depth_noise * z * z * gaussian(h + 7);
      const bool hole = !truth && uniform(mix(h + 11)) < o.hole_fraction;
      depth[i] = hole || !(z > 0) ? 0.0f : static_cast<float>(z);
    }
  }
  if (!truth && o.flying_pixels > 0) {
    const int job = frame * o.cameras + cam_i;  // as before truth views were added
    add_flying_pixels(o, mix(o.seed ^ 0xF1F1ull ^ static_cast<uint64_t>(job)), &depth);
  }
  char name[64];
  std::snprintf(name, sizeof(name), "%04d", frame);
  Status s = write_image(base + "/colour-" + name + ".png", o.width, o.height, 3, PixelType::kUInt8,
                         rgb.data(), nullptr);
  if (s.is_ok() && eight_bit) {
    const std::vector<uint8_t> levels =
        inverse_depth_8bit(depth, o.depth_8bit_near, o.depth_8bit_far);
    s = write_image(base + "/depth-" + name + ".png", o.width, o.height, 1, PixelType::kUInt8,
                    levels.data(), nullptr);
  } else if (s.is_ok()) {
    s = write_image(base + "/depth-" + name + ".exr", o.width, o.height, 1, PixelType::kFloat,
                    depth.data(), "Z");
  }
  if (s.is_ok()) {
    s = write_image(base + "/ids-" + name + ".png", o.width, o.height, 1, PixelType::kUInt8,
                    ids.data(), nullptr);
  }
  return s;
}

}  // namespace

uint32_t synth_trace(double time, const double origin[3], const double dir[3], double* dist,
                     double normal[3], double albedo[3], SynthScene scene) {
  Hit hit;
  trace(scene, time, Vector3d(origin[0], origin[1], origin[2]),
        Vector3d(dir[0], dir[1], dir[2]).normalized(), &hit);
  if (hit.id == kSynthNone) return kSynthNone;
  *dist = hit.t;
  for (int i = 0; i < 3; ++i) {
    normal[i] = hit.n[i];
    albedo[i] = hit.albedo[i];
  }
  return hit.id;
}

Status synthesise(const SynthOptions& o, const std::string& out_dir, Capture* capture) {
  if (o.cameras < 1 || o.width < 8 || o.height < 8 || o.frames < 1 || !(o.fps > 0)) {
    return Status::invalid_argument(
        "synth: need cameras >= 1, width/height >= 8, frames >= 1, fps > 0");
  }
  const bool eight_bit = o.depth_8bit_near > 0 || o.depth_8bit_far > 0;
  if (eight_bit && !(o.depth_8bit_near > 0 && o.depth_8bit_far > o.depth_8bit_near)) {
    return Status::invalid_argument("synth: --depth-8bit NEAR:FAR needs 0 < NEAR < FAR (metres)");
  }
  if (!(o.flying_pixels >= 0 && o.flying_pixels <= 1)) {
    return Status::invalid_argument("synth: --flying-pixels is a share of the edge pixels, 0 to 1");
  }
  Capture c;
  c.name = std::string(o.scene == SynthScene::kLounge ? "synth-lounge" : "synth") + "-seed" +
           std::to_string(o.seed);
  c.path = out_dir + "/capture.toml";
  c.dir = out_dir;
  c.fps = o.fps;
  c.first_frame = 0;
  c.last_frame = o.frames - 1;
  c.units_per_metre = 1.0;
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return Status::io_error(out_dir + ": cannot create folder: " + ec.message());
  for (int i = 0; i < o.cameras; ++i) {
    CaptureCamera cc;
    cc.camera = make_camera(o, i);
    cc.colour = cc.camera.name + "/colour-{frame:04}.png";
    cc.depth = cc.camera.name + (eight_bit ? "/depth-{frame:04}.png" : "/depth-{frame:04}.exr");
    cc.ids = cc.camera.name + "/ids-{frame:04}.png";
    cc.encoding.kind =
        eight_bit ? DepthEncoding::Kind::kMsrInverse8 : DepthEncoding::Kind::kExrMetres;
    cc.encoding.min_z = o.depth_8bit_near;
    cc.encoding.max_z = o.depth_8bit_far;
    const std::string d = out_dir + "/" + cc.camera.name;
    if (::mkdir(d.c_str(), 0755) != 0 && errno != EEXIST) {
      return Status::io_error(d + ": cannot create folder");
    }
    c.cameras.push_back(cc);
  }

  // The truth views (no noise, no holes, float depth), in truth/NAME/, and their manifest.
  Capture truth = c;
  truth.name = c.name + "-truth";
  truth.dir = out_dir + "/truth";
  truth.path = truth.dir + "/views.toml";
  truth.cameras.clear();
  for (const std::string& kind : o.truth_views) {
    std::vector<Camera> cams;
    if (!truth_cameras(o, kind, &cams)) {
      return Status::invalid_argument("synth: --truth-views: unknown kind '" + kind +
                                      "' (midway, above or dolly)");
    }
    for (Camera& cam : cams) {
      CaptureCamera cc;
      cc.camera = cam;
      cc.colour = cam.name + "/colour-{frame:04}.png";
      cc.depth = cam.name + "/depth-{frame:04}.exr";
      cc.ids = cam.name + "/ids-{frame:04}.png";
      std::filesystem::create_directories(truth.dir + "/" + cam.name, ec);
      if (ec) return Status::io_error(truth.dir + "/" + cam.name + ": cannot create folder");
      truth.cameras.push_back(cc);
    }
  }

  std::mutex err_mu;
  Status first_error;
  std::atomic<bool> failed{false};
  const int views = o.cameras + static_cast<int>(truth.cameras.size());
  const int jobs = views * o.frames;
  int written = 0;  // under err_mu
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(0, jobs, [&](int job) {
      if (failed.load()) return;
      const int view = job % views, frame = job / views;
      const bool is_truth = view >= o.cameras;
      const CaptureCamera& cc = is_truth ? truth.cameras[view - o.cameras] : c.cameras[view];
      const Status s = render_view(o, cc.camera, is_truth ? -1 : view, frame,
                                   (is_truth ? truth.dir : out_dir) + "/" + cc.camera.name);
      std::lock_guard<std::mutex> l(err_mu);
      if (!s.is_ok() && !failed.exchange(true)) first_error = s;
      ++written;
      if (s.is_ok() && o.on_progress) o.on_progress(written, jobs);
    });
  });
  if (failed.load()) return first_error;
  HV_RETURN_IF_ERROR(save_capture(c, c.path));
  if (!truth.cameras.empty()) HV_RETURN_IF_ERROR(save_capture(truth, truth.path));
  *capture = std::move(c);
  return Status::ok();
}

std::string synth_object_name(uint32_t id) {
  static const char* const kNames[] = {"none",   "floor", "walls", "table", "ball",
                                       "figure", "sofa",  "plant", "roller"};
  return id < std::size(kNames) ? kNames[id] : "id " + std::to_string(id);
}

}  // namespace hv
