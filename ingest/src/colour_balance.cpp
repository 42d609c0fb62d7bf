// Per-camera colour balance from overlapping samples (ingest/colour_balance.h).
#include "ingest/colour_balance.h"

#include <oneapi/tbb/parallel_for.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <sstream>

#include "ingest/ingest.h"
#include "store/base/json_text.h"
#include "store/model/colour.h"
#include "store/spatial/surfel_kdtree.h"

namespace hv {
namespace {

// Two samples of one surface seen by two cameras: their linear colours.
struct Pair {
  uint16_t a, b;
  float ca[3], cb[3];
};

// The frame's samples of every camera, back-projected as ingest does (with the balance
// the capture already has).
Status frame_samples(const Capture& capture, int frame,
                     std::vector<std::vector<Hypersurfel>>* out) {
  out->assign(capture.cameras.size(), {});
  BackprojectStats stats;
  for (size_t c = 0; c < capture.cameras.size(); ++c) {
    HV_RETURN_IF_ERROR(backproject_camera_frame(capture, static_cast<int>(c), frame,
                                                BackprojectOptions{}, &(*out)[c], &stats));
  }
  return Status::ok();
}

// Pairs every stride-th sample (in pixel order, both ways) of camera a with its nearest
// sample of camera b on the same surface.
void pair_cameras(const std::vector<Hypersurfel>& sa, const std::vector<Hypersurfel>& sb,
                  const SurfelKdTree& tb, const Camera& cam_a, uint16_t a, uint16_t b,
                  const ColourBalanceOptions& o, double radius, std::vector<Pair>* out) {
  const float r2 = static_cast<float>(radius * radius);
  const float min_dot = static_cast<float>(std::cos(o.max_normal_deg * M_PI / 180));
  const int stride = std::max(1, o.stride);
  for (const Hypersurfel& s : sa) {
    const uint64_t pixel = s.id & (kIdMaxPixels - 1);
    if ((pixel % cam_a.width) % stride != 0 || (pixel / cam_a.width) % stride != 0) continue;
    if (s.flags & kFlagBoundary) continue;
    uint32_t j = 0;
    float d2 = 0;
    if (knn_within(tb, s.position, 1, r2, &j, &d2) == 0) continue;
    const Hypersurfel& t = sb[j];
    if (t.flags & kFlagBoundary) continue;
    if (s.normal[0] * t.normal[0] + s.normal[1] * t.normal[1] + s.normal[2] * t.normal[2] < min_dot)
      continue;
    Pair p{a, b, {}, {}};
    for (int c = 0; c < 3; ++c) {
      p.ca[c] = srgb_to_linear(s.colour[c]);
      p.cb[c] = srgb_to_linear(t.colour[c]);
    }
    out->push_back(p);
  }
}

// RMS of the paired colours' difference in 8-bit sRGB levels, with gains and offsets.
double rms_levels(const std::vector<Pair>& pairs, const std::vector<CameraBalance>& bal) {
  double se = 0;
  for (const Pair& p : pairs) {
    for (int c = 0; c < 3; ++c) {
      const float x = static_cast<float>(bal[p.a].gain[c] * p.ca[c] + bal[p.a].offset[c]);
      const float y = static_cast<float>(bal[p.b].gain[c] * p.cb[c] + bal[p.b].offset[c]);
      const double d = double(linear_to_srgb8(x)) - linear_to_srgb8(y);
      se += d * d;
    }
  }
  return pairs.empty() ? 0 : std::sqrt(se / (3.0 * pairs.size()));
}

}  // namespace

std::string ColourBalanceReport::to_json() const {
  std::ostringstream o;
  o << "{\"pairs\": " << pairs << ", \"rms_levels_before\": " << rms_before
    << ", \"rms_levels_after\": " << rms_after << ", \"seconds\": " << seconds
    << ", \"cameras\": [";
  for (size_t i = 0; i < cameras.size(); ++i) {
    const CameraBalance& c = cameras[i];
    o << (i ? ", " : "") << "{\"name\": " << json_quoted(c.camera) << ", \"pairs\": " << c.pairs
      << ", \"gain\": [" << c.gain[0] << ", " << c.gain[1] << ", " << c.gain[2]
      << "], \"offset\": [" << c.offset[0] << ", " << c.offset[1] << ", " << c.offset[2] << "]}";
  }
  o << "]}";
  return o.str();
}

Status estimate_colour_balance(const Capture& capture, const ColourBalanceOptions& o,
                               ColourBalanceReport* report) {
  const auto start = std::chrono::steady_clock::now();
  const size_t n = capture.cameras.size();
  if (n < 2)
    return Status::invalid_argument(capture.path + ": colour balance needs at least 2 cameras");
  int ref = -1;
  if (!o.reference.empty()) {
    for (size_t c = 0; c < n; ++c) {
      if (capture.cameras[c].camera.name == o.reference) ref = static_cast<int>(c);
    }
    if (ref < 0) {
      return Status::invalid_argument("reference camera '" + o.reference + "' is not in " +
                                      capture.path + " (cameras: " + capture.camera_names() + ")");
    }
  }
  std::vector<int> frames = o.frames;
  if (frames.empty()) {
    frames = {capture.first_frame, (capture.first_frame + capture.last_frame) / 2,
              capture.last_frame};
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  }
  for (int f : frames) {
    if (f < capture.first_frame || f > capture.last_frame) {
      return Status::invalid_argument("frame " + std::to_string(f) + " is outside " + capture.path +
                                      "'s frames " + std::to_string(capture.first_frame) + ".." +
                                      std::to_string(capture.last_frame));
    }
  }
  const double radius = o.radius_m * capture.units_per_metre;
  std::vector<Pair> pairs;
  for (int f : frames) {
    std::vector<std::vector<Hypersurfel>> samples;
    HV_RETURN_IF_ERROR(frame_samples(capture, f, &samples));
    std::vector<SurfelCloud> clouds;
    clouds.reserve(n);
    std::vector<std::unique_ptr<SurfelKdTree>> trees;
    for (size_t c = 0; c < n; ++c) {
      clouds.push_back(SurfelCloud{samples[c]});
      trees.push_back(std::make_unique<SurfelKdTree>(
          3, clouds.back(), nanoflann::KDTreeSingleIndexAdaptorParams(16)));
      trees.back()->buildIndex();
    }
    // Every ordered pair of cameras, in parallel; gathered in a fixed order.
    std::vector<std::vector<Pair>> found(n * n);
    tbb::parallel_for(size_t{0}, n * n, [&](size_t k) {
      const size_t a = k / n, b = k % n;
      if (a == b) return;
      pair_cameras(samples[a], samples[b], *trees[b], capture.cameras[a].camera,
                   static_cast<uint16_t>(a), static_cast<uint16_t>(b), o, radius, &found[k]);
    });
    for (const std::vector<Pair>& v : found) pairs.insert(pairs.end(), v.begin(), v.end());
  }
  report->cameras.assign(n, CameraBalance{});
  for (size_t c = 0; c < n; ++c) report->cameras[c].camera = capture.cameras[c].camera.name;
  for (const Pair& p : pairs) {
    ++report->cameras[p.a].pairs;
    ++report->cameras[p.b].pairs;
  }
  for (size_t c = 0; c < n; ++c) {
    if (report->cameras[c].pairs == 0) {
      return Status::invalid_argument(capture.path + ": camera '" + capture.cameras[c].camera.name +
                                      "' shares no surface with another camera in frames " +
                                      std::to_string(frames.front()) + ".." +
                                      std::to_string(frames.back()) + " (within " +
                                      std::to_string(o.radius_m) + " m): nothing to balance it by");
    }
  }
  report->pairs = pairs.size();
  // Per channel, robustly and without the bias noise on both sides gives a regression:
  // for each pair of cameras (a, b), the median over their pairs of log c_b - log c_a
  // is log g_a - log g_b; the log gains are solved by least squares over the camera
  // pairs (weighted by their pair counts) with their mean 0 (or the reference's 0). The
  // offsets likewise from the medians of g_b c_b - g_a c_a, after the gains. Dark pairs
  // (below 2 % linear) say little about a gain and are left out of it.
  auto solve = [&](const std::vector<std::vector<std::vector<double>>>& diffs,
                   std::vector<double>* x) {
    Eigen::MatrixXd A =
        Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
    for (size_t a = 0; a < n; ++a) {
      for (size_t b = 0; b < n; ++b) {
        std::vector<double> d = diffs[a][b];
        if (d.empty()) continue;
        std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
        const double m = d[d.size() / 2], w = static_cast<double>(d.size());
        A(a, a) += w;
        A(b, b) += w;
        A(a, b) -= w;
        A(b, a) -= w;
        rhs[a] += w * m;
        rhs[b] -= w * m;
      }
    }
    const double gauge = 1e3 * std::max<size_t>(1, pairs.size());
    Eigen::VectorXd row = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
    for (size_t c = 0; c < n; ++c) row[c] = ref < 0 || static_cast<int>(c) == ref ? 1 : 0;
    A += gauge * row * row.transpose();
    const Eigen::VectorXd sol = A.ldlt().solve(rhs);
    x->assign(sol.data(), sol.data() + n);
  };
  for (int ch = 0; ch < 3; ++ch) {
    std::vector<std::vector<std::vector<double>>> diffs(n, std::vector<std::vector<double>>(n));
    for (const Pair& p : pairs) {
      if (p.ca[ch] > 0.02f && p.cb[ch] > 0.02f)
        diffs[p.a][p.b].push_back(std::log(p.cb[ch]) - std::log(p.ca[ch]));
    }
    std::vector<double> log_gain;
    solve(diffs, &log_gain);
    for (auto& row : diffs) {
      for (auto& d : row) d.clear();
    }
    for (const Pair& p : pairs) {
      diffs[p.a][p.b].push_back(std::exp(log_gain[p.b]) * p.cb[ch] -
                                std::exp(log_gain[p.a]) * p.ca[ch]);
    }
    std::vector<double> offset;
    solve(diffs, &offset);
    for (size_t c = 0; c < n; ++c) {
      report->cameras[c].gain[ch] = std::exp(log_gain[c]);
      report->cameras[c].offset[ch] = offset[c];
    }
  }
  std::vector<CameraBalance> identity(n);
  report->rms_before = rms_levels(pairs, identity);
  report->rms_after = rms_levels(pairs, report->cameras);
  report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status::ok();
}

void set_colour_balance(const ColourBalanceReport& report, Capture* capture) {
  for (size_t c = 0; c < capture->cameras.size() && c < report.cameras.size(); ++c) {
    capture->cameras[c].colour_gain = report.cameras[c].gain;
    capture->cameras[c].colour_offset = report.cameras[c].offset;
  }
}

void apply_colour_balance(const CaptureCamera& camera, FrameImages* images) {
  if (!camera.has_colour_balance()) return;
  if (!images->linear.empty()) {  // the file's own precision, quantised once
    for (size_t i = 0; i < images->rgb.size(); ++i) {
      const int c = static_cast<int>(i % 3);
      images->rgb[i] = linear_to_srgb8(
          static_cast<float>(camera.colour_gain[c] * images->linear[i] + camera.colour_offset[c]));
    }
    std::vector<float>().swap(images->linear);
    return;
  }
  uint8_t lut[3][256];
  for (int c = 0; c < 3; ++c) {
    for (int v = 0; v < 256; ++v) {
      lut[c][v] = linear_to_srgb8(
          static_cast<float>(camera.colour_gain[c] * srgb_to_linear(static_cast<uint8_t>(v)) +
                             camera.colour_offset[c]));
    }
  }
  for (size_t i = 0; i < images->rgb.size(); ++i) images->rgb[i] = lut[i % 3][images->rgb[i]];
}

}  // namespace hv
