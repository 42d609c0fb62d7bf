# ops/: slicing, selection and editing (empty for now; see README.md).
add_library(hv_ops INTERFACE)
target_link_libraries(hv_ops INTERFACE hv_store)
