# bench/: the workload CLI (hv_bench, after LevelDB's db_bench) and Google Benchmark
# micro-benchmarks. Figures go to docs/PERFORMANCE.md with the command that made them.
# The quality workload's scoring (leave-one-out and ground-truth views), also linked by
# the render tests (tests/render/novel_view_test.cpp).
add_library(hv_quality STATIC quality.cpp)
target_include_directories(hv_quality PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_quality PUBLIC hv_ingest hv_ops hv_render PRIVATE hv_warnings)

add_executable(hv_bench hv_bench.cpp draco_codec.cpp startup.cpp)
target_include_directories(hv_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(hv_bench PRIVATE HV_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HV_BENCH_HV="$<TARGET_FILE:hv>"
  HV_BENCH_TIME_PROCESS="$<TARGET_FILE:hv_time_process>")
add_dependencies(hv_bench hv hv_time_process)
target_link_libraries(hv_bench PRIVATE hv_quality hv_spatial hv_image hv_ingest hv_ops hv_render hv_jobs hv_warnings draco::draco TBB::tbb
  nanoflann::nanoflann)

# The graph_pcl workload puts PCL's MinCutSegmentation beside hv's cut where libpcl-dev is
# installed (scripts/install-bench-deps.sh); hv itself does not need PCL.
# PCL's CMake package also loads VTK, whose Debian 12 package needs MPI targets; the
# three libraries the workload links are found directly instead.
find_path(HV_PCL_INCLUDE pcl/segmentation/min_cut_segmentation.h PATH_SUFFIXES pcl-1.13)
find_library(HV_PCL_SEGMENTATION pcl_segmentation)
find_library(HV_PCL_SEARCH pcl_search)
find_library(HV_PCL_COMMON pcl_common)
find_library(HV_PCL_KDTREE pcl_kdtree)
if(HV_PCL_INCLUDE AND HV_PCL_SEGMENTATION AND HV_PCL_SEARCH AND HV_PCL_COMMON AND HV_PCL_KDTREE)
  add_library(hv_pcl_mincut STATIC pcl_mincut.cpp)
  target_include_directories(hv_pcl_mincut PRIVATE ${PROJECT_SOURCE_DIR})
  target_include_directories(hv_pcl_mincut SYSTEM PRIVATE ${HV_PCL_INCLUDE})
  target_link_libraries(hv_pcl_mincut PRIVATE Eigen3::Eigen ${HV_PCL_SEGMENTATION} ${HV_PCL_SEARCH}
    ${HV_PCL_KDTREE} ${HV_PCL_COMMON})
  target_link_libraries(hv_bench PRIVATE hv_pcl_mincut)
  target_compile_definitions(hv_bench PRIVATE HV_BENCH_HAVE_PCL=1)
  message(STATUS "hv_bench: PCL found (${HV_PCL_INCLUDE}); the graph_pcl workload is built")
else()
  message(STATUS "hv_bench: PCL not found; the graph_pcl workload is left out (scripts/install-bench-deps.sh)")
endif()

# The open3d workload puts Open3D's RGB-D chain and KDTreeFlann beside hv's ingest and
# nanoflann where libopen3d-dev is installed (scripts/install-bench-deps.sh). Found
# directly, as PCL is: Open3D's CMake package asks for its GUI dependencies.
find_path(HV_OPEN3D_INCLUDE open3d/geometry/PointCloud.h)
find_library(HV_OPEN3D_LIB Open3D)
if(HV_OPEN3D_INCLUDE AND HV_OPEN3D_LIB)
  add_library(hv_open3d_peer STATIC open3d_peer.cpp)
  target_include_directories(hv_open3d_peer PRIVATE ${PROJECT_SOURCE_DIR})
  target_include_directories(hv_open3d_peer SYSTEM PRIVATE ${HV_OPEN3D_INCLUDE})
  target_link_libraries(hv_open3d_peer PRIVATE Eigen3::Eigen TBB::tbb ${HV_OPEN3D_LIB})
  target_link_libraries(hv_bench PRIVATE hv_open3d_peer)
  target_compile_definitions(hv_bench PRIVATE HV_BENCH_HAVE_OPEN3D=1)
  message(STATUS "hv_bench: Open3D found (${HV_OPEN3D_LIB}); the open3d workload is built")
else()
  message(STATUS "hv_bench: Open3D not found; the open3d workload is left out (scripts/install-bench-deps.sh)")
endif()

# Times a process to exit and reads its peak RSS, from a parent small enough not to count.
add_executable(hv_time_process time_process.cpp)

add_executable(hv_micro_bench micro_bench.cpp)
target_include_directories(hv_micro_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_micro_bench PRIVATE hv_spatial hv_ingest hv_ops hv_warnings benchmark::benchmark_main)
