// Meshes through tinyobjloader and CGAL (ingest/media/mesh_input.h). Its own file: CGAL's
// headers are heavy.
#include "ingest/media/mesh_input.h"

#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hv {
namespace {

bool is_obj(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".obj";
}

// tinyobjloader reads leniently: "v zz 1 0" becomes (0, 1, 0) and a face of two
// vertices is dropped. hv refuses such a file first, naming the line.
Status check_obj_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::io_error(path + ": cannot read");
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    std::istringstream words(line);
    std::string kind, w;
    words >> kind;
    const auto at = [&](const std::string& why) {
      return Status::invalid_argument(path + ":" + std::to_string(n) + ": " + why);
    };
    if (kind == "v" || kind == "vt" || kind == "vn") {
      int count = 0;
      while (words >> w) {
        if (w[0] == '#') break;
        char* end = nullptr;
        const double x = std::strtod(w.c_str(), &end);
        if (end != w.c_str() + w.size())
          return at("'" + w.substr(0, 40) + "' is not a number (" + kind + " line)");
        if (!std::isfinite(x))
          return at("'" + w.substr(0, 40) + "' is not a finite number (" + kind + " line)");
        ++count;
      }
      const bool ok = kind == "v"    ? (count == 3 || count == 4 || count == 6 || count == 7)
                      : kind == "vt" ? (count >= 1 && count <= 3)
                                     : count == 3;
      if (!ok) return at("a '" + kind + "' line with " + std::to_string(count) + " numbers");
    } else if (kind == "f") {
      int count = 0;
      while (words >> w) {
        if (w[0] == '#') break;
        // v, v/vt, v//vn or v/vt/vn, each a non-zero integer (negative: relative)
        size_t i = 0;
        for (int part = 0; part < 3 && i <= w.size(); ++part) {
          const size_t j = w.find('/', i);
          const std::string num = w.substr(i, j == std::string::npos ? std::string::npos : j - i);
          if (!(num.empty() && part > 0)) {
            char* end = nullptr;
            const long v = std::strtol(num.c_str(), &end, 10);
            if (num.empty() || end != num.c_str() + num.size() || v == 0) {
              return at("'" + w.substr(0, 40) +
                        "' is not a face vertex (v, v/vt, v//vn or v/vt/vn)");
            }
          }
          if (j == std::string::npos) break;
          i = j + 1;
        }
        ++count;
      }
      if (count < 3)
        return at("a face needs at least 3 vertices; this one has " + std::to_string(count));
    }
  }
  return Status::ok();
}

Status load_obj(const std::string& path, LoadedMesh* out) {
  HV_RETURN_IF_ERROR(check_obj_lines(path));
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;  // a fan per polygon, as for the other formats
  config.vertex_color = false;
  config.mtl_search_path = std::filesystem::path(path).parent_path().string();
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) {
    std::string why = reader.Error();
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    return Status::invalid_argument(path + ": cannot read the OBJ" +
                                    (why.empty() ? "" : " (" + why + ")"));
  }
  const tinyobj::attrib_t& a = reader.GetAttrib();
  const size_t nv = a.vertices.size() / 3, nt = a.texcoords.size() / 2;
  for (size_t v = 0; v < nv; ++v)
    out->mesh.vertices.emplace_back(a.vertices[3 * v], a.vertices[3 * v + 1],
                                    a.vertices[3 * v + 2]);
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
          return Status::invalid_argument(
              path + ": face " + std::to_string(out->mesh.triangles.size()) + " names vertex " +
              std::to_string(i.vertex_index) + " of " + std::to_string(nv));
        }
        tri[k] = static_cast<uint32_t>(i.vertex_index);
        if (i.texcoord_index < 0 || static_cast<size_t>(i.texcoord_index) >= nt) {
          has_uv = false;
        } else {
          tuv[k] = Eigen::Vector2d(a.texcoords[2 * i.texcoord_index],
                                   a.texcoords[2 * i.texcoord_index + 1]);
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
    out->texture =
        (t.is_absolute() ? t : std::filesystem::path(config.mtl_search_path) / t).string();
    break;
  }
  return Status::ok();
}

Status load_soup(const std::string& path, LoadedMesh* out) {
  using Point = CGAL::Simple_cartesian<double>::Point_3;
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  if (!CGAL::IO::read_polygon_soup(path, points, polygons)) {
    return Status::invalid_argument(
        path + ": cannot read the mesh (OBJ, OFF, PLY or STL, by its extension)");
  }
  for (const Point& p : points) out->mesh.vertices.emplace_back(p.x(), p.y(), p.z());
  for (size_t f = 0; f < polygons.size(); ++f) {
    const auto& poly = polygons[f];
    for (size_t v : poly) {
      if (v >= points.size()) {
        return Status::invalid_argument(path + ": face " + std::to_string(f) + " names vertex " +
                                        std::to_string(v) + " of " + std::to_string(points.size()));
      }
    }
    for (size_t k = 2; k < poly.size(); ++k) {  // a fan
      out->mesh.triangles.push_back({static_cast<uint32_t>(poly[0]),
                                     static_cast<uint32_t>(poly[k - 1]),
                                     static_cast<uint32_t>(poly[k])});
    }
  }
  return Status::ok();
}

}  // namespace

Status load_triangle_mesh(const std::string& path, LoadedMesh* out) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return Status::not_found(path + ": no such mesh file");
  *out = LoadedMesh{};
  HV_RETURN_IF_ERROR(is_obj(path) ? load_obj(path, out) : load_soup(path, out));
  if (out->mesh.triangles.empty())
    return Status::invalid_argument(path + ": the mesh has no faces");
  for (size_t v = 0; v < out->mesh.vertices.size(); ++v) {
    if (!out->mesh.vertices[v].allFinite()) {
      return Status::invalid_argument(path + ": vertex " + std::to_string(v) +
                                      " is not finite (nan or inf)");
    }
  }
  return Status::ok();
}

}  // namespace hv
