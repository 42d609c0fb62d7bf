# store/image/: image files. One format a file read and written by hv itself (png.cpp,
# jpeg.cpp, exr.cpp), everything else through the OpenImageIO plugin beside them (oiio/).
add_library(hv_image
  image_file.cpp
  image_direct.cpp
  decoded_reader.cpp
  png.cpp
  jpeg.cpp
  exr.cpp)
target_include_directories(hv_image PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_image PUBLIC hv_base PRIVATE OpenEXR::OpenEXR PNG::PNG JPEG::JPEG ZLIB::ZLIB)

# The image plugin (store/base/plugin.h): the one object that links OpenImageIO, dlopen()ed
# by image_file.cpp when a process first touches an image it does not read itself.
add_library(hv_image_oiio MODULE oiio/image_plugin_oiio.cpp oiio/ocio_colour.cpp)
target_include_directories(hv_image_oiio PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hv_image_oiio PRIVATE OpenImageIO::OpenImageIO hv_warnings)
set_target_properties(hv_image_oiio PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# Whatever links hv_image may touch images: build the plugin with it.
add_dependencies(hv_image hv_image_oiio)
