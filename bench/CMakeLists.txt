# bench/: clraster-device-limits, the device's memory bandwidth and vector arithmetic rate for
# scripts/bench --limits (OpenCL only, always built), and clraster-gl-reference, the OpenGL (Mesa llvmpipe) reference renderer that scripts/bench
# times and compares against clraster. Optional: without EGL and desktop GL (Debian's libegl-dev,
# libgl-dev, libgl1-mesa-dri) the rest of the project builds as before.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/device_limits.cl device_limits_text)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/device_limits_source.h.tmp
     "// Generated from bench/device_limits.cl at configure time. Do not edit.\n"
     "static const char* kDeviceLimitsSource = R\"CLRASTER_KERNEL(${device_limits_text})CLRASTER_KERNEL\";\n")
file(COPY_FILE ${CMAKE_CURRENT_BINARY_DIR}/device_limits_source.h.tmp
     ${CMAKE_CURRENT_BINARY_DIR}/device_limits_source.h ONLY_IF_DIFFERENT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS device_limits.cl)
add_executable(clraster-device-limits device_limits.cpp)
target_include_directories(clraster-device-limits PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(clraster-device-limits PRIVATE clraster_lib)

set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL QUIET COMPONENTS OpenGL EGL)
if(NOT (OpenGL_OpenGL_FOUND AND OpenGL_EGL_FOUND))
  message(STATUS "bench: EGL or OpenGL (GLVND) not found, skipping clraster-gl-reference "
                 "(install libegl-dev libgl-dev libgl1-mesa-dri)")
  return()
endif()

add_executable(clraster-gl-reference gl_reference.cpp)
target_link_libraries(clraster-gl-reference PRIVATE clraster_lib OpenGL::OpenGL OpenGL::EGL)
