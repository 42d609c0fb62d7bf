# ops/: slicing, selection and graph-cut selection; editing to come.
add_library(hv_ops
  src/slice.cpp
  src/slice_reader.cpp
  src/select.cpp
  src/gmm.cpp
  src/cut_graph.cpp
  src/graphcut.cpp
  src/edit.cpp
  src/media_quad.cpp
  src/media_texture.cpp
  src/media_mesh.cpp)
target_include_directories(hv_ops PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_ops PUBLIC hv_store hv_warnings PRIVATE hv_spatial PkgConfig::MAXFLOW TBB::tbb)
