# store/: the spacetime tile store (Env seam, tile codec, manifest, LRU tile cache).
add_library(hv_store
  src/status.cpp
  src/env_posix.cpp
  src/env_mem.cpp
  src/fault_injection_env.cpp
  src/tile_codec.cpp
  src/tile_cache.cpp
  src/store.cpp
  src/version.cpp
  src/store_files.cpp
  src/manifest_log.cpp
  src/check.cpp
  src/toml_text.cpp
  src/values.cpp
  src/camera.cpp
  src/colour.cpp
  src/log.cpp)
target_include_directories(hv_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_store
  PUBLIC hv_warnings Eigen3::Eigen nanoflann::nanoflann  # nanoflann: store/surfel_kdtree.h
         spdlog::spdlog                                # store/log.h
  PRIVATE zstd::libzstd_shared ZLIB::ZLIB nlohmann_json::nlohmann_json)
