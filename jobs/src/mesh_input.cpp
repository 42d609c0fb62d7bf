// Meshes through CGAL (jobs/src/mesh_input.h). Its own file: CGAL's headers are heavy.
#include "jobs/src/mesh_input.h"

#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <filesystem>

namespace hv {

Status load_triangle_mesh(const std::string& path, TriangleMesh* out) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Status::not_found(path + ": no such mesh file");
  using Point = CGAL::Simple_cartesian<double>::Point_3;
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  if (!CGAL::IO::read_polygon_soup(path, points, polygons)) {
    return Status::invalid_argument(path + ": cannot read the mesh (OBJ, OFF, PLY or STL, by its extension)");
  }
  *out = TriangleMesh{};
  for (const Point& p : points) out->vertices.emplace_back(p.x(), p.y(), p.z());
  for (size_t f = 0; f < polygons.size(); ++f) {
    const auto& poly = polygons[f];
    for (size_t v : poly) {
      if (v >= points.size()) {
        return Status::invalid_argument(path + ": face " + std::to_string(f) + " names vertex " + std::to_string(v) +
                                        " of " + std::to_string(points.size()));
      }
    }
    for (size_t k = 2; k < poly.size(); ++k) {  // a fan
      out->triangles.push_back({static_cast<uint32_t>(poly[0]), static_cast<uint32_t>(poly[k - 1]),
                                static_cast<uint32_t>(poly[k])});
    }
  }
  if (out->triangles.empty()) return Status::invalid_argument(path + ": the mesh has no faces");
  return Status::ok();
}

}  // namespace hv
