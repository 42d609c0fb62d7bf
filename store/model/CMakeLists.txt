# store/model/: the data model. The hypersurfel, the spacetime grid and its keys, the
# camera model and the rig's cameras, colour (sRGB and linear light).
add_library(hv_model
  camera.cpp
  colour.cpp
  values.cpp)
target_include_directories(hv_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_model PUBLIC hv_base Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
