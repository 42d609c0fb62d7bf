// Meshes through tinyobjloader and CGAL (jobs/src/mesh_input.h). Its own file: CGAL's
// headers are heavy.
#include "jobs/src/mesh_input.h"

#include <tiny_obj_loader.h>

#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <filesystem>

namespace hv {
namespace {

bool is_obj(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".obj";
}

Status load_obj(const std::string& path, LoadedMesh* out) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;  // a fan per polygon, as for the other formats
  config.vertex_color = false;
  config.mtl_search_path = std::filesystem::path(path).parent_path().string();
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) {
    std::string why = reader.Error();
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    return Status::invalid_argument(path + ": cannot read the OBJ" + (why.empty() ? "" : " (" + why + ")"));
  }
  const tinyobj::attrib_t& a = reader.GetAttrib();
  const size_t nv = a.vertices.size() / 3, nt = a.texcoords.size() / 2;
  for (size_t v = 0; v < nv; ++v) out->mesh.vertices.emplace_back(a.vertices[3 * v], a.vertices[3 * v + 1], a.vertices[3 * v + 2]);
  std::vector<std::array<Eigen::Vector2d, 3>> uv;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    const auto& idx = shape.mesh.indices;
    for (size_t f = 0; f + 2 < idx.size(); f += 3) {
      std::array<uint32_t, 3> tri{};
      std::array<Eigen::Vector2d, 3> tuv;
      bool has_uv = true;
      for (int k = 0; k < 3; ++k) {
        const tinyobj::index_t& i = idx[f + k];
        if (i.vertex_index < 0 || static_cast<size_t>(i.vertex_index) >= nv) {
          return Status::invalid_argument(path + ": face " + std::to_string(out->mesh.triangles.size()) +
                                          " names vertex " + std::to_string(i.vertex_index) + " of " + std::to_string(nv));
        }
        tri[k] = static_cast<uint32_t>(i.vertex_index);
        if (i.texcoord_index < 0 || static_cast<size_t>(i.texcoord_index) >= nt) {
          has_uv = false;
        } else {
          tuv[k] = Eigen::Vector2d(a.texcoords[2 * i.texcoord_index], a.texcoords[2 * i.texcoord_index + 1]);
        }
      }
      out->mesh.triangles.push_back(tri);
      if (has_uv) {
        uv.push_back(tuv);
      } else {
        ++out->faces_without_uv;
      }
    }
  }
  if (out->faces_without_uv == 0) out->mesh.uv = std::move(uv);
  for (const tinyobj::material_t& m : reader.GetMaterials()) {
    if (m.diffuse_texname.empty()) continue;
    std::filesystem::path t(m.diffuse_texname);
    out->texture = (t.is_absolute() ? t : std::filesystem::path(config.mtl_search_path) / t).string();
    break;
  }
  return Status::ok();
}

Status load_soup(const std::string& path, LoadedMesh* out) {
  using Point = CGAL::Simple_cartesian<double>::Point_3;
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  if (!CGAL::IO::read_polygon_soup(path, points, polygons)) {
    return Status::invalid_argument(path + ": cannot read the mesh (OBJ, OFF, PLY or STL, by its extension)");
  }
  for (const Point& p : points) out->mesh.vertices.emplace_back(p.x(), p.y(), p.z());
  for (size_t f = 0; f < polygons.size(); ++f) {
    const auto& poly = polygons[f];
    for (size_t v : poly) {
      if (v >= points.size()) {
        return Status::invalid_argument(path + ": face " + std::to_string(f) + " names vertex " + std::to_string(v) +
                                        " of " + std::to_string(points.size()));
      }
    }
    for (size_t k = 2; k < poly.size(); ++k) {  // a fan
      out->mesh.triangles.push_back({static_cast<uint32_t>(poly[0]), static_cast<uint32_t>(poly[k - 1]),
                                     static_cast<uint32_t>(poly[k])});
    }
  }
  return Status::ok();
}

}  // namespace

Status load_triangle_mesh(const std::string& path, LoadedMesh* out) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Status::not_found(path + ": no such mesh file");
  *out = LoadedMesh{};
  HV_RETURN_IF_ERROR(is_obj(path) ? load_obj(path, out) : load_soup(path, out));
  if (out->mesh.triangles.empty()) return Status::invalid_argument(path + ": the mesh has no faces");
  return Status::ok();
}

}  // namespace hv
