# store/: the spacetime tile store (Env seam, tile codec, manifest, versions, LRU tile
# cache, check). The floors below it are sub-folders with targets of their own:
# base/ (hv_base), model/ (hv_model), image/ (hv_image), spatial/ (hv_spatial);
# docs/architecture.md, "Floors", says what may include what.
add_subdirectory(base)
add_subdirectory(model)
add_subdirectory(image)
add_subdirectory(spatial)

add_library(hv_store
  src/env_posix.cpp
  src/env_mem.cpp
  src/fault_injection_env.cpp
  src/tile_codec.cpp
  src/tile_cache.cpp
  src/store.cpp
  src/store_summary.cpp
  src/block_list.cpp
  src/tile_blocks.cpp
  src/version.cpp
  src/store_files.cpp
  src/manifest_log.cpp
  src/manifest_record.cpp
  src/manifest_replay.cpp
  src/check.cpp)
target_include_directories(hv_store PUBLIC ${PROJECT_SOURCE_DIR})
# The tangent prediction must give the same bits in every build that reads a store: no
# fused multiply-adds (docs/format/store.md, "Tangent prediction"). Neither errno from sqrt
# nor floating-point traps are asked for, so the decoder's normal loop (a square root and a
# division under a condition) is vectorised: the same IEEE operations, the same values.
set_source_files_properties(src/tile_codec.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-fno-trapping-math")
target_link_libraries(hv_store
  PUBLIC hv_model hv_base
  PRIVATE zstd::libzstd_shared ZLIB::ZLIB PkgConfig::DEFLATE nlohmann_json::nlohmann_json)
