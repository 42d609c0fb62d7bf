#pragma once
// Capture manifest: what footage to ingest and how to read it. The TOML schema is
// specified in docs/format/capture.md; load_capture() validates all of it (unknown or
// misspelt keys included) and names file:line:col in every error.
// Plain values; thread-safe to share once loaded.

#include <array>
#include <string>
#include <vector>

#include "store/base/status.h"
#include "store/model/camera.h"

namespace hv {

struct DepthEncoding {
  enum class Kind {
    kExrMetres,    // float EXR, metres; 0 = no depth
    kPng16,        // 16-bit PNG/PGM, `scale` levels per metre; 0 = no depth
    kMsrInverse8,  // MSR 3D video 8-bit inverse depth between min_z and max_z (scene units)
  };
  Kind kind = Kind::kExrMetres;
  double scale = 1000.0;
  double min_z = 0.0, max_z = 0.0;
  bool world_z = false;  // depth is the world z coordinate, not the camera's own z
  const char* kind_name() const;
};

// How a camera's colour files encode light (capture.md "Colour"): kAuto takes float and
// half files as linear light and integer files as sRGB-encoded; kOcio names a colour
// space of the capture's OpenColorIO config (CaptureCamera::ocio_space).
enum class ColourSpace { kAuto, kSrgb, kLinear, kOcio };

struct CaptureCamera {
  Camera camera;
  std::string colour;  // file patterns relative to the manifest's folder; {frame} or {frame:04}
  std::string depth;
  std::string ids;  // optional per-pixel object ids (ground truth); empty if none
  DepthEncoding encoding;
  ColourSpace colour_space = ColourSpace::kAuto;
  std::string ocio_space;       // kOcio: the colour space's name in the capture's config
  std::string colour_space_at;  // "file:line:col" of colour_space, for messages; "" if none
  // Colour balance in linear light, c' = gain c + offset (ingest/colour_balance.h).
  std::array<double, 3> colour_gain{1, 1, 1};
  std::array<double, 3> colour_offset{0, 0, 0};
  bool has_colour_balance() const {
    return colour_gain != std::array<double, 3>{1, 1, 1} ||
           colour_offset != std::array<double, 3>{0, 0, 0};
  }
};

struct Capture {
  std::string path;  // manifest file; "" if built in memory
  std::string dir;   // folder the patterns are relative to
  std::string name;
  double fps = 25.0;
  int first_frame = 0;
  int last_frame = 0;
  double units_per_metre = 1.0;
  // OpenColorIO (capture.md "Colour"): the config, relative to `dir` or absolute ("" =
  // the one $OCIO names, else OIIO's built-in set), and its name for linear light in
  // Rec.709 primaries, the samples' space ("" = the config's scene_linear role).
  std::string ocio_config;
  std::string ocio_working_space;
  std::string ocio_config_at;  // "file:line:col" of ocio_config, for messages; "" if none
  std::vector<CaptureCamera> cameras;

  int frame_count() const { return last_frame - first_frame + 1; }
  // The camera called `name`, or nullptr; the names, comma-separated (for messages).
  const Camera* camera(const std::string& name) const;
  std::string camera_names() const;
  std::string resolve(const std::string& pattern, int frame) const;
  // ocio_config as a path ("" stays "").
  std::string ocio_config_file() const;
  // A stable digest of everything that decides the ingested result.
  std::string fingerprint() const;
  std::string to_string() const;
};

Status load_capture(const std::string& path, Capture* out);
std::string capture_to_toml(const Capture& capture);
Status save_capture(const Capture& capture, const std::string& path);

// Frame fields of file patterns: {frame}, or {frame:N} / {frame:0N} (zero-padded to N
// digits, 1 <= N <= kMaxFrameWidth); and the studios' forms, read as those: printf's
// %d / %04d, Nuke's #### (one # a digit) and Houdini's $F / $F4.
constexpr int kMaxFrameWidth = 10;
// The pattern with every studio frame field rewritten as {frame} / {frame:0N}.
std::string canonical_frame_pattern(const std::string& pattern);
// InvalidArgument naming `where` if a field starting "{frame" is not one of those forms.
Status check_frame_pattern(const std::string& pattern, const std::string& where);
// True if the pattern holds a frame field.
bool has_frame_field(const std::string& pattern);
// Expands the frame fields of a pattern that check_frame_pattern() accepts.
std::string expand_frame_pattern(const std::string& pattern, int frame);

}  // namespace hv
