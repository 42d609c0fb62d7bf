# Tests, one binary per stage. OIIO-linked binaries start slowly (~0.5 s a process,
# shared/docs/toolchain.md), so their tests are discovered but kept few and coarse.
include(GoogleTest)

add_library(hv_test_support STATIC support/test_support.cpp)
target_include_directories(hv_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_test_support PUBLIC hv_store GTest::gtest)
target_compile_definitions(hv_test_support PUBLIC
  HV_BINARY="$<TARGET_FILE:hv>"
  HV_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  HV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HV_BUILD_DIR="${PROJECT_BINARY_DIR}")

add_executable(hv_store_tests
  store/env_test.cpp
  store/tile_codec_test.cpp
  store/block_list_test.cpp
  store/tile_cache_test.cpp
  store/store_test.cpp
  store/version_test.cpp
  store/ordered_pipeline_test.cpp
  store/manifest_record_test.cpp
  store/tile_blocks_test.cpp
  store/fault_injection_test.cpp
  store/corruption_test.cpp
  store/manifest_damage_test.cpp
  store/surfel_kdtree_test.cpp
  store/neighbour_grid_test.cpp
  store/byte_shuffle_test.cpp
  store/colour_test.cpp
  store/image_direct_test.cpp)
target_link_libraries(hv_store_tests PRIVATE hv_test_support hv_image hv_spatial hv_warnings ZLIB::ZLIB zstd::libzstd_shared TBB::tbb GTest::gtest_main)
gtest_discover_tests(hv_store_tests DISCOVERY_TIMEOUT 60)

add_executable(hv_ingest_tests
  ingest/backproject_test.cpp
  ingest/capture_test.cpp
  ingest/msr_reprojection_test.cpp
  ingest/synth_test.cpp
  ingest/ingest_test.cpp
  ingest/colour_space_test.cpp
  ingest/colour_balance_test.cpp)
target_link_libraries(hv_ingest_tests PRIVATE hv_test_support hv_ingest hv_warnings
  OpenImageIO::OpenImageIO GTest::gtest_main)
gtest_discover_tests(hv_ingest_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_executable(hv_cli_tests
  cli/bad_input_test.cpp
  cli/resume_test.cpp
  cli/memory_test.cpp
  cli/demo_test.cpp
  cli/damaged_store_test.cpp
  cli/recovery_test.cpp
  cli/docs_commands_test.cpp
  cli/install_test.cpp
  cli/capture_cli_test.cpp
  cli/edit_job_test.cpp
  cli/versions_cli_test.cpp
  cli/composite_test.cpp
  cli/shot_test.cpp
  cli/disk_full_test.cpp
  cli/plugins_test.cpp)
target_link_libraries(hv_cli_tests PRIVATE hv_test_support hv_ingest hv_ops hv_jobs hv_warnings
  OpenImageIO::OpenImageIO tomlplusplus::tomlplusplus GTest::gtest_main)
add_dependencies(hv_cli_tests hv)
gtest_discover_tests(hv_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

# One binary a stage: ops/, render/ and jobs/ tests each link what their stage needs.
add_executable(hv_ops_tests
  ops/slice_test.cpp
  ops/select_test.cpp
  ops/graphcut_test.cpp
  ops/msr_cut_test.cpp
  ops/view_strokes_test.cpp
  ops/edit_test.cpp)
target_link_libraries(hv_ops_tests PRIVATE hv_test_support hv_ingest hv_ops hv_render hv_jobs hv_warnings
  OpenImageIO::OpenImageIO GTest::gtest_main)
add_dependencies(hv_ops_tests hv)
gtest_discover_tests(hv_ops_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

add_executable(hv_render_tests
  render/splat_test.cpp
  render/export_test.cpp
  render/shadow_test.cpp
  render/camera_path_test.cpp
  render/novel_view_test.cpp)
target_link_libraries(hv_render_tests PRIVATE hv_test_support hv_quality hv_ingest hv_ops hv_render hv_jobs hv_warnings
  OpenImageIO::OpenImageIO OpenVDB::openvdb draco::draco GTest::gtest_main)
add_dependencies(hv_render_tests hv)
gtest_discover_tests(hv_render_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

add_executable(hv_jobs_tests
  jobs/job_parse_test.cpp
  jobs/job_run_test.cpp
  jobs/edit_contract_test.cpp
  jobs/mask_select_test.cpp
  jobs/output_paths_test.cpp
  jobs/farm_test.cpp
  jobs/crash_loop_test.cpp
  jobs/io_fault_test.cpp
  jobs/huge_pages_test.cpp
  jobs/serve_test.cpp
  jobs/select_rename_test.cpp)
target_link_libraries(hv_jobs_tests PRIVATE hv_test_support hv_ingest hv_ops hv_render hv_jobs hv_serve PkgConfig::HTTPLIB hv_warnings
  OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json GTest::gtest_main)
add_dependencies(hv_jobs_tests hv)
gtest_discover_tests(hv_jobs_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# hv_fuzz: mutation fuzzing of the job, capture-manifest and store-manifest parsers
# (docs/reliability.md). The test runs a bounded, seeded batch; longer runs by hand.
add_executable(hv_fuzz fuzz/fuzz_parsers.cpp)
target_include_directories(hv_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(hv_fuzz PRIVATE HV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(hv_fuzz PRIVATE hv_test_support hv_jobs hv_ingest hv_store hv_warnings CLI11::CLI11)
add_test(NAME Fuzz.ParsersSurviveMutations
  COMMAND hv_fuzz --inputs 1500 --seed 1 --timeout 5 --findings ${CMAKE_BINARY_DIR}/fuzz-findings)
set_tests_properties(Fuzz.ParsersSurviveMutations PROPERTIES TIMEOUT 300)

# hv serve's page in Debian's headless chromium, driven by puppeteer-core (tests/browser,
# installed by scripts/install-deps.sh): exit 77, a skip that says why, where either is missing.
find_program(HV_NODE node)
if(HV_NODE)
  add_test(NAME Browser.EditorPage
    COMMAND ${HV_NODE} ${PROJECT_SOURCE_DIR}/tests/browser/editor_test.mjs $<TARGET_FILE:hv> ${CMAKE_BINARY_DIR}/browser-shots)
  set_tests_properties(Browser.EditorPage PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
else()
  message(STATUS "tests: no node; the browser test of hv serve's page is left out (scripts/install-deps.sh installs it)")
endif()

# The include direction between the floors (docs/architecture.md, "Floors").
add_test(NAME Structure.Floors
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/tests/structure/check_floors.cmake)
