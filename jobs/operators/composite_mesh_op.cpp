// composite.mesh: a triangle mesh (OBJ, OFF, PLY, STL through CGAL) sampled into the
// job's store as a new object (paper Sect. 5, "Compositing").
#include "jobs/operators/composite_ops.h"
#include "jobs/src/mesh_input.h"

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
             }};
    add_media_options(&spec_.options);
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }

  Status check_step(const JobStep& s) const override {
    for (double c : s.vec("colour")) {
      if (!(c >= 0 && c <= 255)) return step_error(s, "colour", "each channel is 0 to 255");
    }
    return check_media_options(s);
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
    MediaQuadOptions mo;
    EditOptions o;
    HV_RETURN_IF_ERROR(read_media_options(s, ctx, &mo, &o));
    const uint8_t colour[3] = {static_cast<uint8_t>(s.vec("colour")[0]), static_cast<uint8_t>(s.vec("colour")[1]),
                               static_cast<uint8_t>(s.vec("colour")[2])};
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
