// export.points: the slice in force as a point cloud (PLY, Draco or OpenVDB points).
#include "jobs/operators/operators.h"
#include "render/render.h"

namespace hv {
namespace {

class ExportPointsOp final : public Operator {
 public:
  ExportPointsOp() {
    using T = OptionType;
    spec_ = {"export.points",
             "Write the current slice as a point cloud: PLY (Blender, CloudCompare), Draco or "
             "OpenVDB points (Houdini).",
             {
                 {"output",
                  T::kString,
                  "",
                  "output path with extension; {frame} / {frame:04} expand",
                  true,
                  0,
                  {},
                  /*frame_pattern=*/true},
                 {"format", T::kString, "ply", "ply, drc or vdb"},
                 {"draco_bits", T::kInt, "16", "drc: position quantisation bits"},
                 {"selection", T::kString, "", "export only the samples of this named selection"},
             }};
  }
  OperatorPhase phase() const override { return OperatorPhase::kPerFrame; }
  // The file is encoded in memory before it is published (its rows, the encoder's copy):
  // budgeted as a render's per-sample working set, the bound export units ran under when
  // the runner charged every unit the splatter's.
  size_t work_bytes_per_sample(const JobStep&) const override { return splat_bytes_per_sample(); }

  Status check_step(const JobStep& s) const override {
    const std::string& fmt = s.text("format");
    if (fmt != "ply" && fmt != "drc" && fmt != "vdb") {
      return step_error(s, "format", "must be ply, drc or vdb, not '" + fmt + "'");
    }
    if (s.integer("draco_bits") < 1 || s.integer("draco_bits") > 30)
      return step_error(s, "draco_bits", "must be 1 to 30");
    return Status::ok();
  }

  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    return need_selection(s, "selection", *ctx);
  }

  std::string reads_selection(const JobStep& s) const override { return s.text("selection"); }

  std::vector<std::string> output_files(const JobStep& s, int frame) const override {
    return {expand_frame_pattern(s.text("output"), frame)};
  }

  Status run_unit(const JobStep& s, const UnitContext& ctx, const std::vector<SliceSample>& samples,
                  UnitResult* out) const override {
    const std::string path = expand_frame_pattern(s.text("output"), ctx.frame);
    const std::string& fmt = s.text("format");
    if (fmt == "ply") {
      HV_RETURN_IF_ERROR(write_ply(samples, path, ctx.env));
    } else if (fmt == "drc") {
      HV_RETURN_IF_ERROR(
          write_draco(samples, path, static_cast<int>(s.integer("draco_bits")), ctx.env));
    } else {
      HV_RETURN_IF_ERROR(write_vdb_points(samples, path, ctx.env));
    }
    out->outputs.push_back(path);
    return Status::ok();
  }
};

}  // namespace

const Operator* export_points_operator() {
  static const ExportPointsOp op;
  return &op;
}

}  // namespace hv
