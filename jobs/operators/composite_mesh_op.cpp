// composite.mesh: a triangle mesh (OBJ with its texture, OFF, PLY, STL) sampled into the
// job's store as a new object (paper Sect. 5, "Compositing").
#include "ingest/media/media_input.h"
#include "ingest/media/mesh_input.h"
#include "jobs/operators/composite_ops.h"

namespace hv {
namespace {

class MeshOp final : public Operator {
 public:
  MeshOp() {
    using T = OptionType;
    spec_ = {"composite.mesh",
             "Insert a triangle mesh (OBJ, OFF, PLY or STL) into the scene (Sect. 5, compositing), "
             "sampled on its "
             "surface over a frame range, coloured by its texture (an OBJ's texture coordinates) "
             "or in one colour, "
             "placed and animated by the transform options. The samples form a new object (its own "
             "label, "
             "selectable, transformable). One store transaction.",
             {
                 {"mesh", T::kString, "",
                  "the mesh file (by its extension: .obj, .off, .ply, .stl)", true},
                 {"texture", T::kString, "",
                  "an image mapped by the mesh's texture coordinates (\"\": the OBJ material's "
                  "map_Kd, if any; "
                  "\"none\": colour only)"},
                 {"colour", T::kVector, "[200, 200, 200]",
                  "its colour without a texture, 8-bit sRGB", false, 3},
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
    HV_RETURN_IF_ERROR(add_new_selection(s, "select_as", true, ctx));
    LoadedMesh mesh;  // read before anything runs: one clear error, nothing written
    std::string texture;
    HV_RETURN_IF_ERROR(load(s, &mesh, &texture));
    if (texture.empty()) return Status::ok();
    Status r = check_rgb_image(texture);
    return r.is_ok()
               ? r
               : Status::invalid_argument(s.where(s.text("texture").empty() ? "mesh" : "texture") +
                                          ": " + r.message());
  }

  Status write_store(const JobStep& s, const WriteContext& ctx, StepReport* report) const override {
    LoadedMesh mesh;
    std::string texture_path;
    HV_RETURN_IF_ERROR(load(s, &mesh, &texture_path));
    RgbImage texture;
    if (!texture_path.empty()) {
      Status r = load_rgb_image(texture_path, &texture);
      if (!r.is_ok()) return Status::invalid_argument(s.where("texture") + ": " + r.message());
    }
    MediaQuadOptions mo;
    EditOptions o;
    HV_RETURN_IF_ERROR(read_media_options(s, ctx, &mo, &o));
    const uint8_t colour[3] = {static_cast<uint8_t>(s.vec("colour")[0]),
                               static_cast<uint8_t>(s.vec("colour")[1]),
                               static_cast<uint8_t>(s.vec("colour")[2])};
    MediaMeshStats st;
    Status r = insert_media_mesh(ctx.store, mesh.mesh, colour,
                                 texture_path.empty() ? nullptr : &texture, mo, o, &st);
    if (!r.is_ok()) return step_status(s, "mesh", r);
    report->samples = st.samples;
    return Status::ok();
  }

 private:
  // The mesh, and the texture it is to be coloured by ("" for none): the step's, or its
  // material's. A texture needs texture coordinates on every face.
  static Status load(const JobStep& s, LoadedMesh* mesh, std::string* texture) {
    Status r = load_triangle_mesh(s.text("mesh"), mesh);
    if (!r.is_ok()) return Status::invalid_argument(s.where("mesh") + ": " + r.message());
    const std::string& asked = s.text("texture");
    *texture = asked == "none" ? "" : asked.empty() ? mesh->texture : asked;
    if (texture->empty() || mesh->mesh.uv.size() == mesh->mesh.triangles.size())
      return Status::ok();
    const std::string why = mesh->faces_without_uv
                                ? std::to_string(mesh->faces_without_uv) + " of its " +
                                      std::to_string(mesh->mesh.triangles.size()) +
                                      " faces have no texture coordinates (vt)"
                                : "it has no texture coordinates (only OBJ files carry them here)";
    return Status::invalid_argument(s.where(asked.empty() ? "mesh" : "texture") + ": " +
                                    s.text("mesh") + ": " + "a texture (" + *texture +
                                    ") is given but " + why +
                                    "; give texture = \"none\" "
                                    "to use colour");
  }
};

}  // namespace

const Operator* composite_mesh_operator() {
  static const MeshOp op;
  return &op;
}

}  // namespace hv
