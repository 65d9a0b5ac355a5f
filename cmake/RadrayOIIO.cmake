# Makes the imported targets OpenImageIO::OpenImageIO and OpenImageIO::OpenImageIO_Util.
# Used by the build (RadrayDeps.cmake) and by the installed radrayConfig.cmake.
# Debian's OpenImageIO CMake config refuses to load without openimageio-tools
# (it checks for /usr/bin/iconvert, which pulls in Qt and Mesa) and lists include
# directories that do not exist (see NOTES-deps.md). Make the two targets directly.
find_path(RADRAY_OIIO_INCLUDE OpenImageIO/imageio.h REQUIRED)
find_library(RADRAY_OIIO_LIB OpenImageIO REQUIRED)
find_library(RADRAY_OIIO_UTIL_LIB OpenImageIO_Util REQUIRED)
if(NOT TARGET OpenImageIO::OpenImageIO)
  add_library(OpenImageIO::OpenImageIO_Util UNKNOWN IMPORTED)
  set_target_properties(OpenImageIO::OpenImageIO_Util PROPERTIES
    IMPORTED_LOCATION "${RADRAY_OIIO_UTIL_LIB}" INTERFACE_INCLUDE_DIRECTORIES "${RADRAY_OIIO_INCLUDE}")
  add_library(OpenImageIO::OpenImageIO UNKNOWN IMPORTED)
  set_target_properties(OpenImageIO::OpenImageIO PROPERTIES
    IMPORTED_LOCATION "${RADRAY_OIIO_LIB}" INTERFACE_INCLUDE_DIRECTORIES "${RADRAY_OIIO_INCLUDE}"
    INTERFACE_LINK_LIBRARIES "OpenImageIO::OpenImageIO_Util;OpenEXR::OpenEXR;Imath::Imath")
endif()
