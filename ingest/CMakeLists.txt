# ingest/: captures in (manifest, MSR import, synthetic footage), hypersurfels out.
add_library(hv_ingest
  src/capture.cpp
  src/frame_images.cpp
  src/backproject.cpp
  src/cleanup.cpp
  src/msr_import.cpp
  src/ingest_pipeline.cpp
  src/colour_balance.cpp
  synth/synth.cpp
  synth/props.cpp
  media/media_input.cpp
  media/mask_input.cpp
  media/mesh_input.cpp)
target_include_directories(hv_ingest PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_ingest
  PUBLIC hv_store hv_image hv_warnings Eigen3::Eigen
  PRIVATE hv_spatial TBB::tbb tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
          CGAL::CGAL tinyobjloader::tinyobjloader)  # media/mesh_input.cpp
