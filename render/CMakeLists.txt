# render/: EWA splatting, frame writers, point exports.
add_library(hv_render
  src/splat.cpp
  src/shadow.cpp
  src/image.cpp
  src/camera_path.cpp
  src/ply_export.cpp
  src/draco_export.cpp
  src/vdb_export.cpp
  src/output_file.cpp
  src/pick.cpp)
target_include_directories(hv_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_render
  PUBLIC hv_ops hv_warnings
  PRIVATE TBB::tbb OpenEXR::OpenEXR OpenImageIO::OpenImageIO OpenVDB::openvdb draco::draco)
