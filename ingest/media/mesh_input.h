#pragma once
// Reading the meshes composite.mesh places in the scene: OBJ through tinyobjloader (with
// its texture coordinates and its material's diffuse map), OFF, PLY and STL through
// CGAL's polygon-soup readers; polygons fanned into triangles.
#include <string>

#include "store/base/status.h"
#include "store/model/media.h"

namespace hv {

struct LoadedMesh {
  TriangleMesh mesh;  // mesh.uv filled only when every face has texture coordinates
  std::string
      texture;  // the diffuse map (map_Kd) of the first material naming one, as a path; "" if none
  size_t faces_without_uv = 0;  // OBJ faces with no vt (mesh.uv is empty when > 0)
};

// NotFound or InvalidArgument naming the file: missing, unreadable, no triangles, or a
// face naming a vertex that does not exist.
Status load_triangle_mesh(const std::string& path, LoadedMesh* out);

}  // namespace hv
