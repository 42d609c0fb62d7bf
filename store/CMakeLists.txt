# store/: the spacetime tile store (Env seam, tile codec, manifest, LRU tile cache).
add_library(hv_store
  src/status.cpp
  src/env_posix.cpp
  src/env_mem.cpp
  src/fault_injection_env.cpp
  src/tile_codec.cpp
  src/tile_cache.cpp
  src/store.cpp
  src/block_list.cpp
  src/tile_blocks.cpp
  src/version.cpp
  src/store_files.cpp
  src/manifest_log.cpp
  src/manifest_record.cpp
  src/check.cpp
  src/toml_text.cpp
  src/json_text.cpp
  src/values.cpp
  src/camera.cpp
  src/colour.cpp
  src/log.cpp
  src/plugin.cpp
  src/image_file.cpp
  src/image_direct.cpp
  src/neighbour_grid.cpp)
target_include_directories(hv_store PUBLIC ${PROJECT_SOURCE_DIR})
# The tangent prediction must give the same bits in every build that reads a store: no
# fused multiply-adds (docs/format/store.md, "Tangent prediction"). Neither errno from sqrt
# nor floating-point traps are asked for, so the decoder's normal loop (a square root and a
# division under a condition) is vectorised: the same IEEE operations, the same values.
set_source_files_properties(src/tile_codec.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-fno-trapping-math")
target_link_libraries(hv_store
  PUBLIC hv_warnings Eigen3::Eigen nanoflann::nanoflann  # nanoflann: store/surfel_kdtree.h
         spdlog::spdlog                                # store/log.h
  PRIVATE zstd::libzstd_shared ZLIB::ZLIB PkgConfig::DEFLATE nlohmann_json::nlohmann_json
          OpenEXR::OpenEXR PNG::PNG JPEG::JPEG)             # src/image_direct.cpp

# The image plugin (store/plugin.h): the one object that links OpenImageIO, dlopen()ed by
# store/src/image_file.cpp when a process first touches an image (store/image_file.h).
add_library(hv_image_oiio MODULE oiio/image_plugin_oiio.cpp oiio/ocio_colour.cpp)
target_include_directories(hv_image_oiio PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_image_oiio PRIVATE OpenImageIO::OpenImageIO hv_warnings)
set_target_properties(hv_image_oiio PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
set_property(SOURCE src/plugin.cpp APPEND PROPERTY COMPILE_DEFINITIONS HV_PLUGIN_BUILD_DIR="${PROJECT_BINARY_DIR}")
# Whatever links hv_store may touch images: build the plugin with it.
add_dependencies(hv_store hv_image_oiio)
target_link_libraries(hv_store PRIVATE ${CMAKE_DL_LIBS})
