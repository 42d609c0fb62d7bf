# Every third-party dependency of hv, found once. docs/dependencies.md says why each is here.
# Target names and traps are those verified for Debian 12 (shared/docs/toolchain.md).

find_package(TBB 2021 CONFIG REQUIRED)             # TBB::tbb (CONFIG: OpenVDB's FindTBB would shadow it)
find_package(Imath CONFIG REQUIRED)
find_package(OpenEXR 3 CONFIG REQUIRED)            # OpenEXR::OpenEXR
find_package(OpenImageIO 2.4 CONFIG REQUIRED)      # OpenImageIO::OpenImageIO
# Debian 12: the OIIO target lists /usr/include/opencv4, which exists only with
# libopencv-core-dev; generate fails on a missing include dir, so drop missing dirs.
foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(_dirs OpenImageIO::OpenImageIO ${_prop})
  if(_dirs)
    set(_keep)
    foreach(_d IN LISTS _dirs)
      if(EXISTS "${_d}" OR _d MATCHES "\\$<")
        list(APPEND _keep "${_d}")
      endif()
    endforeach()
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${_prop} "${_keep}")
  endif()
endforeach()
find_package(draco CONFIG REQUIRED)                # draco::draco
find_package(CGAL 5.5 CONFIG REQUIRED)             # CGAL::CGAL (header-only)
find_package(tinyobjloader CONFIG REQUIRED)        # tinyobjloader::tinyobjloader (Debian: version "2rc10", no number to ask for)
find_package(Eigen3 3.4 CONFIG REQUIRED NO_MODULE) # Eigen3::Eigen
find_package(nlohmann_json 3.11 CONFIG REQUIRED)   # nlohmann_json::nlohmann_json
find_package(tomlplusplus 3 CONFIG REQUIRED)       # tomlplusplus::tomlplusplus
find_package(CLI11 2 CONFIG REQUIRED)              # CLI11::CLI11
find_package(spdlog 1.10 CONFIG REQUIRED)          # spdlog::spdlog (store/base/log.h: --log-level)
find_package(nanoflann CONFIG REQUIRED)            # nanoflann::nanoflann
find_package(zstd CONFIG REQUIRED)                 # zstd::libzstd_shared
find_package(ZLIB REQUIRED)                        # ZLIB::ZLIB (crc32 checksums)
find_package(PNG REQUIRED)                         # PNG::PNG (store/image/png.cpp)
find_package(JPEG REQUIRED)                        # JPEG::JPEG (store/image/jpeg.cpp)
find_package(Threads REQUIRED)
include(CGAL_TBB_support)                          # CGAL::TBB_support (after TBB)
include(CGAL_Eigen3_support)                       # CGAL::Eigen3_support (after Eigen3)

# OpenVDB: Debian ships only FindOpenVDB.cmake, outside the default search path.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB 10 REQUIRED)                  # OpenVDB::openvdb (needs libboost-iostreams-dev)

find_package(PkgConfig REQUIRED)
pkg_check_modules(MAXFLOW REQUIRED IMPORTED_TARGET maxflow)   # PkgConfig::MAXFLOW (GPL-3.0+)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)  # PkgConfig::DEFLATE (store/src/crc.h)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # PkgConfig::HTTPLIB (hv serve; Debian builds it as a library)

if(HV_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)              # GTest::gtest_main
endif()
if(HV_BUILD_BENCH)
  find_package(benchmark CONFIG REQUIRED)          # benchmark::benchmark
endif()
