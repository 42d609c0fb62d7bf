# jobs/: job files, the job runner, and the hv command line.
add_subdirectory(system)

add_library(hv_jobs
  src/job_parser.cpp
  src/substitute.cpp
  operators/support/screen_strokes.cpp
  operators/support/view_camera.cpp
  operators/support/transform_options.cpp
  src/runner.cpp
  src/journal.cpp
  src/history.cpp
  operators/support/cut_sessions.cpp
  src/operators_json.cpp
  src/rig_capture.cpp
  src/output_paths.cpp
  operators/operators.cpp
  operators/slice_op.cpp
  operators/select_op.cpp
  operators/graphcut_op.cpp
  operators/select_rename_op.cpp
  operators/selection_target.cpp
  operators/splat_op.cpp
  operators/export_points_op.cpp
  operators/edit_delete_op.cpp
  operators/edit_transform_op.cpp
  operators/edit_clipboard_op.cpp
  operators/edit_paste_op.cpp
  operators/composite_ops.cpp
  operators/composite_quad_op.cpp
  operators/composite_mesh_op.cpp)
target_include_directories(hv_jobs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_jobs
  PUBLIC hv_store hv_system hv_warnings
  PRIVATE hv_ingest hv_ops hv_render TBB::tbb tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)

# The example jobs hv demo --shot runs, built in from docs/examples (one source of truth).
set(_examples ${PROJECT_SOURCE_DIR}/docs/examples/select-figure.toml ${PROJECT_SOURCE_DIR}/docs/examples/fig10-12.toml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_examples})
file(READ ${PROJECT_SOURCE_DIR}/docs/examples/select-figure.toml HV_SELECT_FIGURE_TOML)
file(READ ${PROJECT_SOURCE_DIR}/docs/examples/fig10-12.toml HV_FIG10_12_TOML)
configure_file(cli/example_jobs.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/example_jobs.cpp @ONLY)

# hv serve (jobs/serve/): the editor page over the same library; its page files are built
# into the binary, so an installed hv serves them with nothing else to copy.
set(_page ${CMAKE_CURRENT_SOURCE_DIR}/serve/page)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_page}/index.html ${_page}/editor.js ${_page}/editor.css)
file(READ ${_page}/index.html HV_PAGE_INDEX)
file(READ ${_page}/editor.js HV_PAGE_JS)
file(READ ${_page}/editor.css HV_PAGE_CSS)
configure_file(serve/page_files.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp @ONLY)
add_library(hv_serve
  serve/preview.cpp
  serve/editor_job.cpp
  serve/server.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp)
target_include_directories(hv_serve PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_serve
  PUBLIC hv_jobs hv_warnings
  PRIVATE hv_ops hv_render hv_ingest TBB::tbb PkgConfig::HTTPLIB nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)

add_executable(hv
  cli/cmd_serve.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/example_jobs.cpp
  cli/demo_shot.cpp
  cli/main.cpp
  cli/cmd_synth.cpp
  cli/cmd_capture.cpp
  cli/cmd_ingest.cpp
  cli/cmd_info.cpp
  cli/cmd_check.cpp
  cli/cmd_log.cpp
  cli/cmd_revert.cpp
  cli/cmd_compact.cpp
  cli/cmd_demo.cpp
  cli/cmd_run.cpp
  cli/cmd_submit.cpp)
target_link_libraries(hv PRIVATE hv_jobs hv_serve hv_ingest hv_render CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(hv PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
