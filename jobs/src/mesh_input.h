#pragma once
// Reading the meshes composite.mesh places in the scene: OBJ, OFF, PLY (and STL) through
// CGAL's polygon-soup readers, polygons fanned into triangles.
#include <string>

#include "ops/media.h"
#include "store/status.h"

namespace hv {

// NotFound or InvalidArgument naming the file: missing, unreadable, no triangles, or a
// face naming a vertex that does not exist.
Status load_triangle_mesh(const std::string& path, TriangleMesh* out);

}  // namespace hv
