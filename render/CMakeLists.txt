# render/: EWA splatting and output writers (empty for now; see README.md).
add_library(hv_render INTERFACE)
target_link_libraries(hv_render INTERFACE hv_ops OpenEXR::OpenEXR OpenVDB::openvdb draco::draco)
