# bench/: the workload CLI (hv_bench, after LevelDB's db_bench) and Google Benchmark
# micro-benchmarks. Figures go to docs/PERFORMANCE.md with the command that made them.
add_executable(hv_bench hv_bench.cpp draco_codec.cpp)
target_include_directories(hv_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_bench PRIVATE hv_ingest hv_ops hv_render hv_jobs hv_warnings draco::draco TBB::tbb)

add_executable(hv_micro_bench micro_bench.cpp)
target_include_directories(hv_micro_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_micro_bench PRIVATE hv_ingest hv_warnings benchmark::benchmark_main)
