# render/: EWA splatting, frame writers, point exports.
add_library(hv_render
  src/splat.cpp
  src/shadow.cpp
  src/image.cpp
  src/image_metrics.cpp
  src/camera_path.cpp
  src/ply_export.cpp
  src/draco_export.cpp
  src/vdb_export.cpp
  src/output_file.cpp
  src/pick.cpp
  src/point_warp.cpp)
target_include_directories(hv_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_render
  PUBLIC hv_ops hv_image hv_warnings
  PRIVATE TBB::tbb OpenEXR::OpenEXR draco::draco)
# The splatter's weights (render/src/float4.h) are the same bits in every lane and on
# every machine only if no multiply-add is fused.
set_source_files_properties(src/splat.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")

# The VDB plugin (store/base/plugin.h, render/src/vdb_plugin.h): the one object that links
# OpenVDB, dlopen()ed by write_vdb_points on first use.
add_library(hv_vdb MODULE vdb/vdb_points_plugin.cpp)
target_include_directories(hv_vdb PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_vdb PRIVATE OpenVDB::openvdb hv_warnings)
set_target_properties(hv_vdb PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
add_dependencies(hv_render hv_vdb)
