// composite.image and composite.video: a 2D image, or an image sequence playing as a
// video, on a quad in the scene (paper Sect. 5, "Compositing"), as samples of a new
// object in the job's store.
#include <unistd.h>

#include <Eigen/Geometry>
#include <array>
#include <atomic>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>

#include "ingest/capture.h"  // expand_frame_pattern
#include "ingest/media/media_input.h"
#include "jobs/operators/composite_ops.h"
#include "jobs/src/option_binding.h"  // shortest_number_text
#include "jobs/system/spawn.h"

namespace hv {
namespace {

// A video file (decoded with ffmpeg) rather than an image sequence.
bool is_video_file(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".mp4" || ext == ".mov" || ext == ".mkv" || ext == ".avi" || ext == ".webm" ||
         ext == ".m4v";
}

// A scratch folder removed with everything in it when it goes out of scope.
struct ScratchFolder {
  std::string path;
  ScratchFolder() {
    static std::atomic<int> n{0};
    path = (std::filesystem::temp_directory_path() /
            ("hv-video-" + std::to_string(::getpid()) + "-" + std::to_string(n++)))
               .string();
    std::filesystem::create_directories(path);
  }
  ~ScratchFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

Eigen::Vector3d vec3(const JobStep& s, const std::string& name, size_t at = 0) {
  const auto& v = s.vec(name);
  return Eigen::Vector3d(v[at], v[at + 1], v[at + 2]);
}

class QuadOp final : public Operator {
 public:
  explicit QuadOp(bool video) : video_(video) {
    using T = OptionType;
    spec_.name = video ? "composite.video" : "composite.image";
    spec_.help =
        video
            ? "Play a video file or an image sequence as a 2D video on a quad in the scene (Sect. "
              "5, compositing): store "
              "frame f shows video frame (f - start) at the video's own rate. The samples form a "
              "new "
              "object (its own label, selectable, transformable). One store transaction."
            : "Hang an image (any format OpenImageIO reads; EXR as linear light) on a quad in the "
              "scene "
              "(Sect. 5, compositing), over a frame range. The samples form a new object (its own "
              "label, selectable, transformable). One store transaction.";
    if (video) {
      spec_.options = {
          {"video", T::kString, "",
           "the frames: a path with {frame} or {frame:04} (image sequence), or a video file (.mp4, "
           ".mov, .mkv, "
           ".avi, .webm; decoded with ffmpeg at the store's rate)",
           true},
          {"video_fps", T::kDouble, "0", "image sequence: its frame rate (0: the store's)"},
          {"video_first", T::kInt, "0", "the number of the sequence's first file"},
          {"video_frames", T::kInt, "0",
           "how many files the sequence has (0: count them from video_first)"},
          {"start", T::kInt, "-1",
           "the store frame that shows the video's first frame (-1: the first of frames)"},
          {"loop", T::kBool, "false",
           "after the last video frame, start again (else the quad ends with it)"},
      };
    } else {
      spec_.options = {{"image", T::kString, "", "the image file", true}};
    }
    const std::vector<OptionSpec> place = {
        {"corners", T::kVector, "[]",
         "the quad by its corners: top-left, top-right, bottom-right, bottom-left "
         "(12 numbers, scene units)"},
        {"centre", T::kVector, "[]", "or by its centre (scene units) ...", false, 0},
        {"normal", T::kVector, "[0, 0, 1]", "... the direction it faces (towards its viewers) ...",
         false, 3},
        {"up", T::kVector, "[0, 1, 0]", "... the image's up ...", false, 3},
        {"size", T::kVector, "[1, 0]",
         "... and width, height in scene units (height 0: the image's aspect)", false, 2},
    };
    spec_.options.insert(spec_.options.end(), place.begin(), place.end());
    add_media_options(&spec_.options);
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }

  Status check_step(const JobStep& s) const override {
    const bool corners = s.at("corners").set, centre = s.at("centre").set;
    if (corners == centre)
      return step_error(s, corners ? "centre" : "corners",
                        "place the quad by corners or by centre");
    if (corners && s.vec("corners").size() != 12) {
      return step_error(
          s, "corners",
          "give 4 corners of 3 numbers (12), not " + std::to_string(s.vec("corners").size()));
    }
    if (corners) {
      MediaQuad q;
      if (!MediaQuad::from_corners(corners_of(s).data(), &q)) {
        return step_error(s, "corners",
                          "the corners are not a parallelogram with area (top-left, top-right, "
                          "bottom-right, bottom-left)");
      }
    }
    if (centre && s.vec("centre").size() != 3) return step_error(s, "centre", "give x, y, z");
    if (centre && !(s.vec("size")[0] > 0 && s.vec("size")[1] >= 0)) {
      return step_error(s, "size", "width must be positive and height not negative");
    }
    if (centre && !Eigen::Vector3d(vec3(s, "normal")).cross(vec3(s, "up")).norm()) {
      return step_error(s, "up", "normal and up must be non-zero and not parallel");
    }
    if (video_) {
      const bool file = is_video_file(s.text("video"));
      if (!file && !has_frame_field(s.text("video"))) {
        return step_error(s, "video",
                          "'" + s.text("video") +
                              "' has no {frame} field and is not a video file "
                              "(.mp4, .mov, .mkv, .avi, .webm); a still goes with composite.image");
      }
      if (file && (s.at("video_fps").set || s.at("video_first").set || s.at("video_frames").set)) {
        return step_error(s,
                          s.at("video_fps").set     ? "video_fps"
                          : s.at("video_first").set ? "video_first"
                                                    : "video_frames",
                          "is for image sequences: a video file has its own rate and frames");
      }
      if (s.number("video_fps") < 0) return step_error(s, "video_fps", "must not be negative");
      if (s.integer("video_first") < 0 || s.integer("video_frames") < 0) {
        return step_error(s, s.integer("video_first") < 0 ? "video_first" : "video_frames",
                          "must not be negative");
      }
    }
    return check_media_options(s);
  }

  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    HV_RETURN_IF_ERROR(add_new_selection(s, "select_as", true, ctx));
    // The media must be there before anything runs (one clear error, nothing written).
    if (!video_) {
      Status r = check_rgb_image(s.text("image"));
      return r.is_ok() ? r : Status::invalid_argument(s.where("image") + ": " + r.message());
    }
    if (is_video_file(s.text("video"))) {
      if (!std::filesystem::is_regular_file(s.text("video"))) {
        return step_error(s, "video", s.text("video") + ": no such video file");
      }
      if (run_program({"ffmpeg", "-version"}, true) != 0) {
        return step_error(
            s, "video",
            "reading a video file needs ffmpeg (apt-get install ffmpeg), or give an image "
            "sequence with {frame}");
      }
      return Status::ok();
    }
    const std::string first =
        expand_frame_pattern(s.text("video"), static_cast<int>(s.integer("video_first")));
    Status r = check_rgb_image(first);
    return r.is_ok() ? r : Status::invalid_argument(s.where("video") + ": " + r.message());
  }

  Status write_store(const JobStep& s, const WriteContext& ctx, StepReport* report) const override {
    const Store& store = *ctx.store;
    const double fps = store.options().grid.fps;
    MediaQuadOptions mo;
    EditOptions o;
    HV_RETURN_IF_ERROR(read_media_options(s, ctx, &mo, &o));

    // What each store frame shows.
    std::function<Status(int, std::shared_ptr<const RgbImage>*)> image_at;
    std::shared_ptr<RgbImage> still;
    std::map<int64_t, std::shared_ptr<const RgbImage>> decoded;  // the last video frame only
    int64_t video_frames = video_ ? s.integer("video_frames") : 0;
    std::string pattern;                           // the sequence's file names
    std::unique_ptr<ScratchFolder> decoded_files;  // a video file's frames, while the step runs
    if (!video_) {
      still = std::make_shared<RgbImage>();
      Status r = load_rgb_image(s.text("image"), still.get());
      if (!r.is_ok()) return Status::invalid_argument(s.where("image") + ": " + r.message());
      image_at = [&](int, std::shared_ptr<const RgbImage>* out) {
        *out = still;
        return Status::ok();
      };
    } else {
      int64_t first_file = s.integer("video_first");
      double vfps = s.number("video_fps") > 0 ? s.number("video_fps") : fps;
      pattern = s.text("video");
      if (is_video_file(pattern)) {
        // Decoded once into numbered PNGs at the store's rate (ffmpeg's fps filter does the
        // rate conversion by timestamps), then read a frame at a time like a sequence.
        decoded_files = std::make_unique<ScratchFolder>();
        const std::vector<std::string> argv = {"ffmpeg",
                                               "-nostdin",
                                               "-v",
                                               "error",
                                               "-i",
                                               s.text("video"),
                                               "-vf",
                                               "fps=" + shortest_number_text(fps),
                                               "-start_number",
                                               "0",
                                               decoded_files->path + "/f-%06d.png"};
        if (run_program(argv, false) != 0) {
          return step_error(s, "video", s.text("video") + ": ffmpeg could not decode it");
        }
        pattern = decoded_files->path + "/f-{frame:06}.png";
        first_file = 0;
        vfps = fps;
        video_frames = 0;
      }
      if (video_frames == 0) {  // count the sequence
        while (std::filesystem::exists(
            expand_frame_pattern(pattern, static_cast<int>(first_file + video_frames)))) {
          ++video_frames;
        }
      }
      if (video_frames == 0) return step_error(s, "video", s.text("video") + ": no frames");
      const int start =
          s.integer("start") >= 0 ? static_cast<int>(s.integer("start")) : mo.first_frame;
      if (!s.flag("loop")) {  // the quad ends with the video
        const int last_shown = start + static_cast<int>(std::ceil(video_frames * fps / vfps)) - 1;
        mo.first_frame = std::max(mo.first_frame, start);
        mo.last_frame = std::min(mo.last_frame, last_shown);
        if (mo.last_frame < mo.first_frame) {
          return step_error(s, "start",
                            "the video (" + std::to_string(video_frames) + " frames at " +
                                shortest_number_text(vfps) + " fps from store frame " +
                                std::to_string(start) + ") is not shown on any of the frames");
        }
      }
      image_at = [&, first_file, vfps, start](int f,
                                              std::shared_ptr<const RgbImage>* out) -> Status {
        // Store frame f shows video frame floor((f - start) * vfps / fps): its own rate.
        int64_t k = static_cast<int64_t>(std::floor((f - start) * vfps / fps + 1e-9));
        if (s.flag("loop")) k = ((k % video_frames) + video_frames) % video_frames;
        auto it = decoded.find(k);
        if (it == decoded.end()) {
          auto img = std::make_shared<RgbImage>();
          const std::string path = expand_frame_pattern(pattern, static_cast<int>(first_file + k));
          Status r = load_rgb_image(path, img.get());
          if (!r.is_ok()) return Status::invalid_argument(s.where("video") + ": " + r.message());
          decoded.clear();  // frames come in order: one decoded frame at a time
          it = decoded.emplace(k, img).first;
        }
        *out = it->second;
        return Status::ok();
      };
    }
    std::shared_ptr<const RgbImage> first_shown;  // its aspect sizes a quad given by centre
    HV_RETURN_IF_ERROR(image_at(mo.first_frame, &first_shown));
    MediaQuad quad;
    if (s.at("corners").set) {
      MediaQuad::from_corners(corners_of(s).data(), &quad);
    } else {
      const double w = s.vec("size")[0];
      const double h =
          s.vec("size")[1] > 0 ? s.vec("size")[1] : w * first_shown->height / first_shown->width;
      MediaQuad::from_centre(vec3(s, "centre"), vec3(s, "normal"), vec3(s, "up"), w, h, &quad);
    }
    MediaQuadStats st;
    Status r = insert_media_quad(ctx.store, quad, mo, image_at, o, &st);
    if (!r.is_ok()) return step_status(s, video_ ? "video" : "image", r);
    report->samples = st.samples;
    return Status::ok();
  }

 private:
  static std::array<Eigen::Vector3d, 4> corners_of(const JobStep& s) {
    return {vec3(s, "corners", 0), vec3(s, "corners", 3), vec3(s, "corners", 6),
            vec3(s, "corners", 9)};
  }
  bool video_;
};

}  // namespace

const Operator* composite_image_operator() {
  static const QuadOp op(false);
  return &op;
}

const Operator* composite_video_operator() {
  static const QuadOp op(true);
  return &op;
}

}  // namespace hv
