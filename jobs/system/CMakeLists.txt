# jobs/system/: what hv asks of the operating system. Programs run without a shell
# (spawn), the re-exec onto transparent huge pages, the machine's memory and cores, and the
# progress line on a terminal.
add_library(hv_system
  spawn.cpp
  huge_pages.cpp
  resources.cpp
  progress.cpp)
target_include_directories(hv_system PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_system PUBLIC hv_base)
