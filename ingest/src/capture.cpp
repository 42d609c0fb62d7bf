// Capture manifest reading and writing (docs/format/capture.md).
#include "ingest/capture.h"

#include <toml++/toml.h>

#include <Eigen/Geometry>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "store/base/did_you_mean.h"
#include "store/base/hash.h"
#include "store/base/json_text.h"
#include "store/base/toml_text.h"
#include "store/model/hypersurfel.h"

namespace hv {
namespace {

std::string loc(const std::string& file, const toml::source_region& r) {
  return file + ":" + std::to_string(r.begin.line) + ":" + std::to_string(r.begin.column);
}

// Every key of `table` must be in `allowed`; a misspelt one is named with a suggestion.
Status check_keys(const std::string& file, const toml::table& table, const std::string& where,
                  const std::set<std::string>& allowed) {
  for (const auto& [k, v] : table) {
    const std::string key(k.str());
    if (allowed.count(key)) continue;
    const std::string best = closest_name(key, allowed);
    std::string msg = loc(file, k.source()) + ": unknown key '" + where + key + "'";
    if (!best.empty()) msg += " (did you mean '" + where + best + "'?)";
    return Status::invalid_argument(msg);
  }
  return Status::ok();
}

// Typed access with located errors.
class Reader {
 public:
  Reader(std::string file, const toml::table& t, std::string where)
      : file_(std::move(file)), t_(t), where_(std::move(where)) {}

  const toml::node* node(const std::string& key) const { return t_.get(key); }
  std::string at(const std::string& key) const {
    const toml::node* n = node(key);
    return n ? loc(file_, n->source()) : loc(file_, t_.source());
  }
  std::string name(const std::string& key) const { return where_ + key; }

  Status number(const std::string& key, double* out, bool required) const {
    const toml::node* n = node(key);
    if (!n) {
      if (!required) return Status::ok();
      return Status::invalid_argument(at(key) + ": missing key '" + name(key) + "'");
    }
    if (auto v = n->value<double>()) {
      *out = *v;
      if (!std::isfinite(*out))
        return Status::invalid_argument(at(key) + ": '" + name(key) + "' is not finite");
      return Status::ok();
    }
    return Status::invalid_argument(at(key) + ": '" + name(key) + "' must be a number");
  }
  Status integer(const std::string& key, int* out, bool required) const {
    const toml::node* n = node(key);
    if (!n) {
      if (!required) return Status::ok();
      return Status::invalid_argument(at(key) + ": missing key '" + name(key) + "'");
    }
    if (auto v = n->value_exact<int64_t>()) {
      if (*v < std::numeric_limits<int>::min() || *v > std::numeric_limits<int>::max()) {
        return Status::invalid_argument(at(key) + ": '" + name(key) + "' is out of range");
      }
      *out = static_cast<int>(*v);
      return Status::ok();
    }
    return Status::invalid_argument(at(key) + ": '" + name(key) + "' must be an integer");
  }
  Status string(const std::string& key, std::string* out, bool required) const {
    const toml::node* n = node(key);
    if (!n) {
      if (!required) return Status::ok();
      return Status::invalid_argument(at(key) + ": missing key '" + name(key) + "'");
    }
    if (auto v = n->value_exact<std::string>()) {
      *out = *v;
      return Status::ok();
    }
    return Status::invalid_argument(at(key) + ": '" + name(key) + "' must be a string");
  }
  // A rows x cols array of numbers (rows == 1: a flat array of cols numbers).
  Status matrix(const std::string& key, int rows, int cols, std::vector<double>* out) const {
    const toml::node* n = node(key);
    const std::string shape =
        rows == 1 ? std::to_string(cols) + " numbers"
                  : std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers";
    auto bad = [&] {
      return Status::invalid_argument(at(key) + ": '" + name(key) + "' must be an array of " +
                                      shape);
    };
    if (!n) return Status::invalid_argument(at(key) + ": missing key '" + name(key) + "'");
    const toml::array* a = n->as_array();
    if (!a) return bad();
    out->clear();
    auto take_row = [&](const toml::array& row) {
      if (static_cast<int>(row.size()) != cols) return false;
      for (const toml::node& e : row) {
        auto v = e.value<double>();
        if (!v || !std::isfinite(*v)) return false;
        out->push_back(*v);
      }
      return true;
    };
    if (rows == 1) return take_row(*a) ? Status::ok() : bad();
    if (static_cast<int>(a->size()) != rows) return bad();
    for (const toml::node& r : *a) {
      if (!r.as_array() || !take_row(*r.as_array())) return bad();
    }
    return Status::ok();
  }

 private:
  std::string file_;
  const toml::table& t_;
  std::string where_;
};

Status parse_encoding(const std::string& file, const toml::table& t, const std::string& where,
                      DepthEncoding* e) {
  HV_RETURN_IF_ERROR(check_keys(file, t, where, {"kind", "scale", "min_z", "max_z", "z"}));
  Reader r(file, t, where);
  std::string kind;
  HV_RETURN_IF_ERROR(r.string("kind", &kind, true));
  if (kind == "exr-metres") {
    e->kind = DepthEncoding::Kind::kExrMetres;
  } else if (kind == "png16") {
    e->kind = DepthEncoding::Kind::kPng16;
    HV_RETURN_IF_ERROR(r.number("scale", &e->scale, true));
    if (!(e->scale > 0))
      return Status::invalid_argument(r.at("scale") + ": '" + r.name("scale") + "' must be > 0");
  } else if (kind == "msr-inverse8") {
    e->kind = DepthEncoding::Kind::kMsrInverse8;
    HV_RETURN_IF_ERROR(r.number("min_z", &e->min_z, true));
    HV_RETURN_IF_ERROR(r.number("max_z", &e->max_z, true));
    if (!(e->min_z > 0) || !(e->max_z > e->min_z)) {
      return Status::invalid_argument(r.at("min_z") + ": need 0 < '" + r.name("min_z") + "' < '" +
                                      r.name("max_z") + "'");
    }
  } else {
    return Status::invalid_argument(r.at("kind") + ": unknown depth encoding '" + kind + "' in '" +
                                    r.name("kind") + "' (known: exr-metres, png16, msr-inverse8)");
  }
  std::string z = "camera";
  HV_RETURN_IF_ERROR(r.string("z", &z, false));
  if (z != "camera" && z != "world") {
    return Status::invalid_argument(r.at("z") + ": '" + r.name("z") +
                                    "' must be \"camera\" or \"world\"");
  }
  e->world_z = z == "world";
  return Status::ok();
}

Status parse_camera(const std::string& file, const toml::table& t, int index, CaptureCamera* cc) {
  const std::string where = "camera[" + std::to_string(index) + "].";
  HV_RETURN_IF_ERROR(
      check_keys(file, t, where,
                 {"name", "width", "height", "K", "distortion", "world_to_camera", "position",
                  "orientation", "origin", "colour", "colour_space", "colour_gain", "colour_offset",
                  "depth", "ids", "depth_encoding", "depth_error"}));
  Reader r(file, t, where);
  Camera& cam = cc->camera;
  cam.name = "cam" + std::to_string(index);
  HV_RETURN_IF_ERROR(r.string("name", &cam.name, false));
  HV_RETURN_IF_ERROR(r.integer("width", &cam.width, true));
  HV_RETURN_IF_ERROR(r.integer("height", &cam.height, true));
  std::vector<double> m;
  HV_RETURN_IF_ERROR(r.matrix("K", 3, 3, &m));
  cam.K = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m.data());
  if (r.node("distortion")) {
    HV_RETURN_IF_ERROR(r.matrix("distortion", 1, 2, &m));
    cam.k1 = m[0];
    cam.k2 = m[1];
  }
  const bool has_rt = r.node("world_to_camera") != nullptr;
  const bool has_pose = r.node("position") || r.node("orientation");
  if (has_rt == has_pose) {
    return Status::invalid_argument(
        r.at("name") + ": " + where +
        " give exactly one pose: world_to_camera, or position + orientation");
  }
  if (has_rt) {
    HV_RETURN_IF_ERROR(r.matrix("world_to_camera", 3, 4, &m));
    Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> rt(m.data());
    cam.R = rt.leftCols<3>();
    cam.t = rt.col(3);
  } else {
    std::vector<double> p, q;
    HV_RETURN_IF_ERROR(r.matrix("position", 1, 3, &p));
    HV_RETURN_IF_ERROR(r.matrix("orientation", 1, 4, &q));
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::abs(norm - 1.0) > 1e-3) {
      return Status::invalid_argument(r.at("orientation") + ": '" + where +
                                      "orientation' is not a unit quaternion [w, x, y, z] (norm " +
                                      std::to_string(norm) + ")");
    }
    const Eigen::Quaterniond cam_to_world(q[0], q[1], q[2], q[3]);
    cam.R = cam_to_world.normalized().toRotationMatrix().transpose();
    cam.t = -cam.R * Eigen::Vector3d(p[0], p[1], p[2]);
  }
  std::string origin = "top-left";
  HV_RETURN_IF_ERROR(r.string("origin", &origin, false));
  if (origin != "top-left" && origin != "bottom-left") {
    return Status::invalid_argument(r.at("origin") + ": '" + where +
                                    "origin' must be \"top-left\" or \"bottom-left\"");
  }
  cam.bottom_left_origin = origin == "bottom-left";
  const std::string cam_name = where.substr(0, where.size() - 1);
  HV_RETURN_IF_ERROR(
      cam.validate(r.at("K") + ": " + cam_name,
                   r.at(has_rt ? "world_to_camera" : "orientation") + ": " + cam_name));
  HV_RETURN_IF_ERROR(r.string("colour", &cc->colour, true));
  std::string space = "auto";
  HV_RETURN_IF_ERROR(r.string("colour_space", &space, false));
  if (space.empty()) {
    return Status::invalid_argument(
        r.at("colour_space") + ": '" + where +
        "colour_space' must be \"auto\", "
        "\"srgb\", \"linear\" or a colour space of the OpenColorIO config, not empty");
  }
  cc->colour_space = space == "srgb"     ? ColourSpace::kSrgb
                     : space == "linear" ? ColourSpace::kLinear
                     : space == "auto"   ? ColourSpace::kAuto
                                         : ColourSpace::kOcio;
  if (cc->colour_space == ColourSpace::kOcio) cc->ocio_space = space;
  if (r.node("colour_space")) cc->colour_space_at = r.at("colour_space");
  for (const char* key : {"colour_gain", "colour_offset"}) {
    if (!r.node(key)) continue;
    const bool gain = key[7] == 'g';
    HV_RETURN_IF_ERROR(r.matrix(key, 1, 3, &m));
    for (int c = 0; c < 3; ++c) {
      if (gain ? !(m[c] > 0 && m[c] <= 100) : !(m[c] >= -1 && m[c] <= 1)) {
        return Status::invalid_argument(r.at(key) + ": '" + r.name(key) + "' must hold 3 numbers " +
                                        (gain ? "in (0, 100]" : "in [-1, 1]") +
                                        " (red, green, blue, linear light)");
      }
      (gain ? cc->colour_gain : cc->colour_offset)[c] = m[c];
    }
  }
  HV_RETURN_IF_ERROR(r.string("depth", &cc->depth, true));
  HV_RETURN_IF_ERROR(r.number("depth_error", &cc->camera.depth_error, false));
  if (!(cc->camera.depth_error >= 0 && cc->camera.depth_error <= 0.5)) {
    return Status::invalid_argument(
        r.at("depth_error") + ": '" + r.name("depth_error") +
        "' must be in [0, 0.5] (the depth's standard deviation as a fraction of the distance)");
  }
  HV_RETURN_IF_ERROR(r.string("ids", &cc->ids, false));
  for (const char* key : {"colour", "depth", "ids"}) {
    const std::string& p = key[0] == 'c' ? cc->colour : key[0] == 'd' ? cc->depth : cc->ids;
    HV_RETURN_IF_ERROR(check_frame_pattern(p, r.at(key) + ": '" + r.name(key) + "'"));
  }
  const toml::node* enc = r.node("depth_encoding");
  if (!enc || !enc->as_table()) {
    return Status::invalid_argument(r.at("depth_encoding") + ": missing table '" + where +
                                    "depth_encoding'");
  }
  return parse_encoding(file, *enc->as_table(), where + "depth_encoding.", &cc->encoding);
}

std::string fmt_double(double v) {
  char b[40];
  auto r = std::to_chars(b, b + sizeof(b), v);  // shortest text that reads back exactly
  std::string s(b, r.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // stay a TOML float
  return s;
}

}  // namespace

const char* DepthEncoding::kind_name() const {
  switch (kind) {
    case Kind::kExrMetres:
      return "exr-metres";
    case Kind::kPng16:
      return "png16";
    case Kind::kMsrInverse8:
      return "msr-inverse8";
  }
  return "?";
}

namespace {

// Parses the field at pattern[i] ("{frame" ...): its width (0: none) and its end.
bool parse_frame_field(const std::string& pattern, size_t i, int* width, size_t* end) {
  const size_t close = pattern.find('}', i);
  if (close == std::string::npos) return false;
  const std::string spec = pattern.substr(i + 6, close - i - 6);  // "" or ":04"
  *end = close + 1;
  *width = 0;
  if (spec.empty()) return true;
  if (spec[0] != ':' || spec.size() < 2 || spec.size() > 4) return false;
  const std::string digits = spec.substr(spec[1] == '0' && spec.size() > 2 ? 2 : 1);
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) return false;
  *width = std::stoi(digits);
  return *width >= 1 && *width <= kMaxFrameWidth;
}

}  // namespace

Status check_frame_pattern(const std::string& pattern, const std::string& where) {
  for (size_t i = pattern.find("{frame"); i != std::string::npos;
       i = pattern.find("{frame", i + 1)) {
    int width = 0;
    size_t end = 0;
    if (!parse_frame_field(pattern, i, &width, &end)) {
      const size_t close = pattern.find('}', i);
      const std::string field =
          pattern.substr(i, close == std::string::npos ? 12 : std::min<size_t>(close - i + 1, 24));
      return Status::invalid_argument(where + ": bad frame field '" + field +
                                      "' (use {frame}, or {frame:N} / {frame:0N} "
                                      "with N from 1 to " +
                                      std::to_string(kMaxFrameWidth) + ")");
    }
  }
  return Status::ok();
}

std::string canonical_frame_pattern(const std::string& p) {
  auto field = [](int width) {
    return width > 1 ? "{frame:0" + std::to_string(width) + "}" : std::string("{frame}");
  };
  auto digit = [&](size_t k) { return k < p.size() && p[k] >= '0' && p[k] <= '9'; };
  std::string out;
  size_t i = 0;
  while (i < p.size()) {
    if (p[i] == '%') {  // printf: %d, %4d, %04d
      size_t j = i + 1;
      if (j < p.size() && p[j] == '0') ++j;
      size_t k = j;
      while (digit(k) && k - j < 2) ++k;
      const int width = k > j ? std::stoi(p.substr(j, k - j)) : 0;
      if (k < p.size() && p[k] == 'd' && width <= kMaxFrameWidth) {
        out += field(width);
        i = k + 1;
        continue;
      }
    } else if (p[i] == '#') {  // Nuke and Shake: one # a digit
      size_t k = i;
      while (k < p.size() && p[k] == '#') ++k;
      if (static_cast<int>(k - i) <= kMaxFrameWidth) {
        out += field(static_cast<int>(k - i));
        i = k;
        continue;
      }
    } else if (p[i] == '$' && i + 1 < p.size() && p[i + 1] == 'F') {  // Houdini: $F, $F4
      size_t k = i + 2;
      int width = 0;
      if (digit(k) && p[k] != '0') width = p[k++] - '0';
      const bool word =
          k < p.size() && (std::isalnum(static_cast<unsigned char>(p[k])) || p[k] == '_');
      if (!word) {  // $FOO is not a frame field
        out += field(width);
        i = k;
        continue;
      }
    }
    out += p[i++];
  }
  return out;
}

bool has_frame_field(const std::string& pattern) {
  return canonical_frame_pattern(pattern).find("{frame") != std::string::npos;
}

std::string expand_frame_pattern(const std::string& studio_pattern, int frame) {
  const std::string pattern = canonical_frame_pattern(studio_pattern);
  std::string out;
  size_t i = 0;
  while (i < pattern.size()) {
    int width = 0;
    size_t end = 0;
    if (pattern.compare(i, 6, "{frame") == 0 && parse_frame_field(pattern, i, &width, &end)) {
      char b[32];
      std::snprintf(b, sizeof(b), "%0*d", width, frame);
      out += b;
      i = end;
      continue;
    }
    out += pattern[i++];
  }
  return out;
}

const Camera* Capture::camera(const std::string& name) const {
  for (const CaptureCamera& cc : cameras) {
    if (cc.camera.name == name) return &cc.camera;
  }
  return nullptr;
}

std::string Capture::camera_names() const {
  std::string names;
  for (const CaptureCamera& cc : cameras) names += (names.empty() ? "" : ", ") + cc.camera.name;
  return names;
}

std::string Capture::ocio_config_file() const {
  if (ocio_config.empty() || ocio_config[0] == '/') return ocio_config;
  return dir.empty() ? ocio_config : dir + "/" + ocio_config;
}

std::string Capture::resolve(const std::string& pattern, int frame) const {
  std::string p = expand_frame_pattern(pattern, frame);
  if (!p.empty() && p[0] == '/') return p;
  return dir.empty() ? p : dir + "/" + p;
}

std::string Capture::fingerprint() const {
  // FNV-1a over the canonical TOML form plus the folder the files are read from, made
  // canonical too: the same manifest named by another spelling of its path is the same.
  // depth_error is the renderer's alone: ingest makes the same samples with any (the rig
  // it records carries it, for renders without the manifest).
  Capture c = *this;
  for (CaptureCamera& cc : c.cameras) cc.camera.depth_error = 0;
  std::error_code ec;
  std::filesystem::path folder =
      std::filesystem::weakly_canonical(std::filesystem::absolute(dir, ec), ec);
  const std::string text = capture_to_toml(c) + "\n#dir=" + (ec ? dir : folder.string());
  return fnv1a_hex(text);
}

std::string Capture::to_string() const {
  std::ostringstream o;
  o << "Capture{" << name << " " << cameras.size() << " cameras, frames " << first_frame << ".."
    << last_frame << " at " << fps << " fps}";
  return o.str();
}

Status load_capture(const std::string& path, Capture* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::not_found(path + ": cannot open capture manifest");
  std::stringstream text;
  text << in.rdbuf();
  HV_RETURN_IF_ERROR(check_toml_text(path, text.str()));
  toml::table root;
  try {
    root = toml::parse(text.str(), path);
  } catch (const toml::parse_error& e) {
    return Status::invalid_argument(loc(path, e.source()) + ": " + std::string(e.description()));
  }
  Capture c;
  c.path = path;
  const size_t slash = path.find_last_of('/');
  c.dir = slash == std::string::npos ? "." : path.substr(0, slash);
  HV_RETURN_IF_ERROR(check_keys(path, root, "",
                                {"format", "name", "fps", "frames", "units_per_metre",
                                 "ocio_config", "ocio_working_space", "camera"}));
  Reader r(path, root, "");
  int format = 1;
  HV_RETURN_IF_ERROR(r.integer("format", &format, false));
  if (format != 1) {
    return Status::invalid_argument(r.at("format") + ": capture format " + std::to_string(format) +
                                    " is not supported (this hv reads format 1)");
  }
  HV_RETURN_IF_ERROR(r.string("name", &c.name, false));
  HV_RETURN_IF_ERROR(r.number("fps", &c.fps, true));
  if (!(c.fps > 0)) return Status::invalid_argument(r.at("fps") + ": 'fps' must be > 0");
  std::vector<double> fr;
  HV_RETURN_IF_ERROR(r.matrix("frames", 1, 2, &fr));
  // Range first: converting a float outside int's range is undefined behaviour.
  // Sample ids carry the frame in 28 bits (store/model/hypersurfel.h).
  constexpr double kMaxFrame = static_cast<double>(kIdMaxFrames - 1);
  const bool in_range = fr[0] >= 0 && fr[1] >= 0 && fr[0] <= kMaxFrame && fr[1] <= kMaxFrame;
  c.first_frame = in_range ? static_cast<int>(fr[0]) : -1;
  c.last_frame = in_range ? static_cast<int>(fr[1]) : -1;
  if (!in_range || fr[0] != c.first_frame || fr[1] != c.last_frame ||
      c.last_frame < c.first_frame) {
    return Status::invalid_argument(
        r.at("frames") + ": 'frames' must be [first, last] integers with 0 <= first <= last <= " +
        std::to_string(kIdMaxFrames - 1));
  }
  HV_RETURN_IF_ERROR(r.number("units_per_metre", &c.units_per_metre, false));
  if (!(c.units_per_metre > 0)) {
    return Status::invalid_argument(r.at("units_per_metre") + ": 'units_per_metre' must be > 0");
  }
  HV_RETURN_IF_ERROR(r.string("ocio_config", &c.ocio_config, false));
  if (r.node("ocio_config")) c.ocio_config_at = r.at("ocio_config");
  HV_RETURN_IF_ERROR(r.string("ocio_working_space", &c.ocio_working_space, false));
  const toml::array* cams = root["camera"].as_array();
  if (!cams || cams->empty()) {
    return Status::invalid_argument(path + ": no [[camera]] tables");
  }
  if (cams->size() > kIdMaxCameras) {
    return Status::invalid_argument(loc(path, (*cams)[kIdMaxCameras].source()) + ": more than " +
                                    std::to_string(kIdMaxCameras) +
                                    " cameras (sample ids hold 10 bits of camera)");
  }
  int index = 0;
  for (const toml::node& n : *cams) {
    if (!n.as_table())
      return Status::invalid_argument(loc(path, n.source()) + ": camera must be a table");
    CaptureCamera cc;
    HV_RETURN_IF_ERROR(parse_camera(path, *n.as_table(), index, &cc));
    if (static_cast<uint64_t>(cc.camera.width) * static_cast<uint64_t>(cc.camera.height) >
        kIdMaxPixels) {
      return Status::invalid_argument(loc(path, n.source()) + ": camera " + cc.camera.name +
                                      " is " + std::to_string(cc.camera.width) + "x" +
                                      std::to_string(cc.camera.height) + ", more than " +
                                      std::to_string(kIdMaxPixels) +
                                      " pixels (sample ids hold 25 bits of pixel index)");
    }
    // Jobs, strokes and renders name cameras: two of one name would be one camera to them.
    for (size_t k = 0; k < c.cameras.size(); ++k) {
      if (c.cameras[k].camera.name == cc.camera.name) {
        const toml::node* name = n.as_table()->get("name");
        return Status::invalid_argument(loc(path, name ? name->source() : n.source()) +
                                        ": camera[" + std::to_string(index) + "] is named '" +
                                        cc.camera.name + "', as camera[" + std::to_string(k) +
                                        "] is; give each camera its own name");
      }
    }
    c.cameras.push_back(std::move(cc));
    ++index;
  }
  *out = std::move(c);
  return Status::ok();
}

// A TOML basic string: JSON's escapes are TOML's, and DEL, which TOML forbids raw.
static std::string toml_quoted(const std::string& text) {
  std::string q = json_quoted(text), out;
  for (char ch : q) out += ch == '\x7f' ? std::string("\\u007F") : std::string(1, ch);
  return out;
}

std::string capture_to_toml(const Capture& c) {
  std::ostringstream o;
  o << "# hv capture manifest (docs/format/capture.md)\n"
    << "format = 1\n"
    << "name = " << toml_quoted(c.name) << "\n"
    << "fps = " << fmt_double(c.fps) << "\n"
    << "frames = [" << c.first_frame << ", " << c.last_frame << "]\n"
    << "units_per_metre = " << fmt_double(c.units_per_metre) << "\n";
  if (!c.ocio_config.empty()) o << "ocio_config = " << toml_quoted(c.ocio_config) << "\n";
  if (!c.ocio_working_space.empty())
    o << "ocio_working_space = " << toml_quoted(c.ocio_working_space) << "\n";
  for (const CaptureCamera& cc : c.cameras) {
    const Camera& cam = cc.camera;
    o << "\n[[camera]]\n"
      << "name = " << toml_quoted(cam.name) << "\n"
      << "width = " << cam.width << "\nheight = " << cam.height << "\n"
      << "K = [";
    for (int i = 0; i < 3; ++i) {
      o << (i ? ", [" : "[") << fmt_double(cam.K(i, 0)) << ", " << fmt_double(cam.K(i, 1)) << ", "
        << fmt_double(cam.K(i, 2)) << "]";
    }
    o << "]\n";
    if (cam.k1 != 0.0 || cam.k2 != 0.0) {
      o << "distortion = [" << fmt_double(cam.k1) << ", " << fmt_double(cam.k2) << "]\n";
    }
    o << "world_to_camera = [";
    for (int i = 0; i < 3; ++i) {
      o << (i ? ", [" : "[") << fmt_double(cam.R(i, 0)) << ", " << fmt_double(cam.R(i, 1)) << ", "
        << fmt_double(cam.R(i, 2)) << ", " << fmt_double(cam.t(i)) << "]";
    }
    o << "]\n"
      << "origin = \"" << (cam.bottom_left_origin ? "bottom-left" : "top-left") << "\"\n"
      << "colour = " << toml_quoted(cc.colour) << "\n"
      << (cc.colour_space == ColourSpace::kAuto   ? std::string()
          : cc.colour_space == ColourSpace::kSrgb ? std::string("colour_space = \"srgb\"\n")
          : cc.colour_space == ColourSpace::kLinear
              ? std::string("colour_space = \"linear\"\n")
              : "colour_space = " + toml_quoted(cc.ocio_space) + "\n");
    if (cc.has_colour_balance()) {
      o << "colour_gain = [" << fmt_double(cc.colour_gain[0]) << ", "
        << fmt_double(cc.colour_gain[1]) << ", " << fmt_double(cc.colour_gain[2]) << "]\n"
        << "colour_offset = [" << fmt_double(cc.colour_offset[0]) << ", "
        << fmt_double(cc.colour_offset[1]) << ", " << fmt_double(cc.colour_offset[2]) << "]\n";
    }
    o << "depth = " << toml_quoted(cc.depth) << "\n";
    if (cc.camera.depth_error > 0)
      o << "depth_error = " << fmt_double(cc.camera.depth_error) << "\n";
    if (!cc.ids.empty()) o << "ids = " << toml_quoted(cc.ids) << "\n";
    o << "depth_encoding = { kind = \"" << cc.encoding.kind_name() << "\"";
    if (cc.encoding.kind == DepthEncoding::Kind::kPng16)
      o << ", scale = " << fmt_double(cc.encoding.scale);
    if (cc.encoding.kind == DepthEncoding::Kind::kMsrInverse8) {
      o << ", min_z = " << fmt_double(cc.encoding.min_z)
        << ", max_z = " << fmt_double(cc.encoding.max_z);
    }
    o << ", z = \"" << (cc.encoding.world_z ? "world" : "camera") << "\" }\n";
  }
  return o.str();
}

Status save_capture(const Capture& capture, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return Status::io_error(path + ": cannot write capture manifest");
    f << capture_to_toml(capture);
    if (!f) return Status::io_error(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    return Status::io_error(path + ": rename failed");
  return Status::ok();
}

}  // namespace hv
