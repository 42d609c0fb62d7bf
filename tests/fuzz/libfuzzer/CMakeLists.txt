# libFuzzer harnesses, one binary per input format (docs/reliability.md, "Fuzzing").
# Built only with -DHV_LIBFUZZER=ON under clang; scripts/fuzz.sh builds and runs them.
set(_targets job capture tile manifest image)
foreach(t ${_targets})
  add_executable(hv_fuzz_${t} ${t}_fuzzer.cpp)
  target_include_directories(hv_fuzz_${t} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(hv_fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(hv_fuzz_job PRIVATE hv_jobs)
target_link_libraries(hv_fuzz_capture PRIVATE hv_ingest)
target_link_libraries(hv_fuzz_tile PRIVATE hv_store ZLIB::ZLIB)
target_link_libraries(hv_fuzz_manifest PRIVATE hv_store)
target_link_libraries(hv_fuzz_image PRIVATE hv_ingest)
add_custom_target(hv_fuzz_all DEPENDS hv_fuzz_job hv_fuzz_capture hv_fuzz_tile hv_fuzz_manifest hv_fuzz_image)
