# store/base/: the floor every hv target stands on. Status, the log, one hash, one ordered
# pipeline, names with a did-you-mean, TOML and JSON text helpers and the plugin loader.
# It includes nothing of hv's above it (tests/structure/floors_test.cmake).
add_library(hv_base
  status.cpp
  log.cpp
  toml_text.cpp
  json_text.cpp
  plugin.cpp)
target_include_directories(hv_base PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_base
  PUBLIC hv_warnings spdlog::spdlog TBB::tbb  # log.h; ordered_pipeline.h
  PRIVATE nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
# Where the plugins lie in a build tree (store/base/plugin.cpp looks there first).
set_property(SOURCE plugin.cpp APPEND PROPERTY COMPILE_DEFINITIONS HV_PLUGIN_BUILD_DIR="${PROJECT_BINARY_DIR}")
