// composite.mesh: a triangle mesh (OBJ, OFF, PLY, STL through CGAL) sampled into the
// job's store as a new object (paper Sect. 5, "Compositing").
#include "jobs/operators/edit_ops.h"
#include "jobs/src/mesh_input.h"
#include "jobs/src/transform_options.h"
#include "ops/media.h"

namespace hv {
namespace {

class MeshOp final : public Operator {
 public:
  MeshOp() {
    using T = OptionType;
    spec_ = {"composite.mesh",
             "Insert a triangle mesh (OBJ, OFF, PLY or STL) into the scene (Sect. 5, compositing), sampled on its "
             "surface in one colour over a frame range, placed and animated by the transform options. The samples "
             "form a new object (its own label, selectable, transformable). One store transaction.",
             {
                 {"mesh", T::kString, "", "the mesh file (by its extension: .obj, .off, .ply, .stl)", true},
                 {"colour", T::kVector, "[200, 200, 200]", "its colour, 8-bit sRGB", false, 3},
                 {"frames", T::kVector, "[-1, -1]", "first and last store frame it is shown on (-1: the store's)", false,
                  2},
                 {"spacing", T::kDouble, "0.01", "sample spacing along each face, metres"},
                 {"label", T::kInt, "0", "the samples' label, the EXR id channel (0: 8388608 + the object id)"},
                 {"select_as", T::kString, "", "the samples form (or join) this selection"},
             }};
    add_transform_options(&spec_.options);
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }

  Status check_step(const JobStep& s) const override {
    for (double c : s.vec("colour")) {
      if (!(c >= 0 && c <= 255)) return step_error(s, "colour", "each channel is 0 to 255");
    }
    if (!(s.number("spacing") > 0)) return step_error(s, "spacing", "must be positive");
    if (s.integer("label") < 0 || s.integer("label") > 0xffffffffll) return step_error(s, "label", "must fit 32 bits");
    if (!s.text("follow").empty()) {
      return step_error(s, "follow", "follow is for edit.transform and edit.clone: insert the mesh with select_as, "
                                     "then transform that selection with follow");
    }
    return check_transform_options(s);
  }

  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    if (!s.text("select_as").empty()) ctx->selections.insert(s.text("select_as"));
    TriangleMesh mesh;  // read before anything runs: one clear error, nothing written
    Status r = load_triangle_mesh(s.text("mesh"), &mesh);
    return r.is_ok() ? r : Status::invalid_argument(s.where("mesh") + ": " + r.message());
  }

  Status write_store(const JobStep& s, const WriteContext& ctx, StepReport* report) const override {
    TriangleMesh mesh;
    Status r = load_triangle_mesh(s.text("mesh"), &mesh);
    if (!r.is_ok()) return Status::invalid_argument(s.where("mesh") + ": " + r.message());
    const Store& store = *ctx.store;
    MediaQuadOptions mo;
    mo.spacing_m = s.number("spacing");
    mo.label = static_cast<uint32_t>(s.integer("label"));
    const auto& fr = s.vec("frames");
    mo.first_frame = fr[0] >= 0 ? static_cast<int>(fr[0]) : *store.frames().begin();
    mo.last_frame = fr[1] >= 0 ? static_cast<int>(fr[1]) : *store.frames().rbegin();
    if (mo.last_frame < mo.first_frame) return step_error(s, "frames", "the last frame is before the first");
    const uint8_t colour[3] = {static_cast<uint8_t>(s.vec("colour")[0]), static_cast<uint8_t>(s.vec("colour")[1]),
                               static_cast<uint8_t>(s.vec("colour")[2])};
    EditOptions o;
    o.map = transform_of(s, store.options().grid.fps);
    HV_RETURN_IF_ERROR(animation_of(s, store, o.map, &o.animate));
    o.select_as = s.text("select_as");
    o.buffer_bytes = ctx.mem_bytes / 4;
    MediaMeshStats st;
    r = insert_media_mesh(ctx.store, mesh, colour, mo, o, &st);
    if (!r.is_ok()) return r.with_context(s.where("mesh"));
    report->samples = st.samples;
    return Status::ok();
  }
};

}  // namespace

const Operator* composite_mesh_operator() {
  static const MeshOp op;
  return &op;
}

}  // namespace hv
