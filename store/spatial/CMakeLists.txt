# store/spatial/: spatial search over samples. A k-d tree of hypersurfels (nanoflann) and
# a uniform neighbour grid.
add_library(hv_spatial neighbour_grid.cpp)
target_include_directories(hv_spatial PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_spatial PUBLIC hv_model nanoflann::nanoflann)
