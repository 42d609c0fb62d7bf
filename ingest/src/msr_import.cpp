#include "ingest/msr_import.h"

#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "store/image/image_file.h"

namespace hv {
namespace {

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) {
    s.replace(p, from.size(), to);
  }
  return s;
}

std::string absolute(const std::string& path) {
  char buf[PATH_MAX];
  if (realpath(path.c_str(), buf)) return buf;
  return path;
}

// Numbers of the calibration file with the line each came from.
struct Token {
  double value;
  int line;
};

}  // namespace

Status import_msr(const MsrImportOptions& opt, Capture* out) {
  std::ifstream in(opt.calib_path);
  if (!in) return Status::not_found(opt.calib_path + ": cannot open MSR calibration file");
  std::vector<Token> tokens;
  std::string line;
  for (int ln = 1; std::getline(in, line); ++ln) {
    std::istringstream ls(line);
    std::string word;
    while (ls >> word) {
      char* end = nullptr;
      const double v = std::strtod(word.c_str(), &end);
      if (end == word.c_str() || *end != '\0') {
        return Status::invalid_argument(opt.calib_path + ":" + std::to_string(ln) +
                                        ": not a number: '" + word + "'");
      }
      tokens.push_back({v, ln});
    }
  }
  // Each block: index, K (9), distortion (2), [R|t] (12) = 24 numbers.
  constexpr size_t kBlock = 24;
  if (tokens.empty() || tokens.size() % kBlock != 0) {
    const int ln = tokens.empty() ? 1 : tokens.back().line;
    return Status::invalid_argument(
        opt.calib_path + ":" + std::to_string(ln) +
        ": expected blocks of 24 numbers (index, 3x3 K, k1 k2, 3x4 [R|t]); got " +
        std::to_string(tokens.size()) + " numbers");
  }
  const std::string root = absolute(
      opt.image_root.empty() ? (opt.calib_path.find('/') == std::string::npos
                                    ? std::string(".")
                                    : opt.calib_path.substr(0, opt.calib_path.find_last_of('/')))
                             : opt.image_root);
  Capture c;
  c.name = "msr";
  c.dir = root;
  c.fps = opt.fps;
  c.units_per_metre = opt.units_per_metre;
  std::map<int, CaptureCamera> by_index;
  for (size_t b = 0; b < tokens.size(); b += kBlock) {
    const int index = static_cast<int>(tokens[b].value);
    CaptureCamera cc;
    Camera& cam = cc.camera;
    cam.name = "cam" + std::to_string(index);
    for (int i = 0; i < 9; ++i) cam.K(i / 3, i % 3) = tokens[b + 1 + i].value;
    cam.k1 = tokens[b + 10].value;
    cam.k2 = tokens[b + 11].value;
    for (int i = 0; i < 12; ++i) {
      const double v = tokens[b + 12 + i].value;
      if (i % 4 == 3) {
        cam.t(i / 4) = v;
      } else {
        cam.R(i / 4, i % 4) = v;
      }
    }
    cam.bottom_left_origin = true;
    const std::string idx = std::to_string(index);
    // Absolute patterns: the manifest may be written anywhere.
    cc.colour = root + "/" + replace_all(opt.colour_pattern, "{cam}", idx);
    cc.depth = root + "/" + replace_all(opt.depth_pattern, "{cam}", idx);
    cc.encoding.kind = DepthEncoding::Kind::kMsrInverse8;
    cc.encoding.min_z = opt.min_z;
    cc.encoding.max_z = opt.max_z;
    cc.encoding.world_z = true;
    cc.camera.depth_error = opt.depth_error;
    by_index[index] = cc;
  }
  std::vector<int> keep = opt.cameras;
  if (keep.empty()) {
    for (const auto& [i, cc] : by_index) keep.push_back(i);
  }
  for (int i : keep) {
    auto it = by_index.find(i);
    if (it == by_index.end()) {
      return Status::invalid_argument(opt.calib_path + ": no camera " + std::to_string(i) +
                                      " in the calibration");
    }
    c.cameras.push_back(it->second);
  }

  // Image size from the first colour image found; frame range from the files present.
  auto present = [&](int frame) {
    for (const CaptureCamera& cc : c.cameras) {
      if (::access(c.resolve(cc.colour, frame).c_str(), R_OK) != 0 ||
          ::access(c.resolve(cc.depth, frame).c_str(), R_OK) != 0) {
        return false;
      }
    }
    return true;
  };
  if (opt.first_frame >= 0) {
    c.first_frame = opt.first_frame;
    c.last_frame = opt.last_frame >= opt.first_frame ? opt.last_frame : opt.first_frame;
  } else {
    int f = 0;
    while (f < 1000 && !present(f)) ++f;
    if (f == 1000) {
      return Status::not_found(root +
                               ": no frame has colour and depth for every camera (looked for " +
                               c.resolve(c.cameras[0].colour, 0) + ")");
    }
    c.first_frame = f;
    while (present(f + 1)) ++f;
    c.last_frame = f;
  }
  // Image size from each camera's first colour image header (ingest checks every file).
  for (CaptureCamera& cc : c.cameras) {
    const std::string first = c.resolve(cc.colour, c.first_frame);
    std::unique_ptr<ImageReader> img;
    HV_RETURN_IF_ERROR(open_image_file(first, &img));
    cc.camera.width = img->info().width;
    cc.camera.height = img->info().height;
    HV_RETURN_IF_ERROR(cc.camera.validate(opt.calib_path + ": camera " + cc.camera.name));
  }
  *out = std::move(c);
  return Status::ok();
}

}  // namespace hv
