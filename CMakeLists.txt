cmake_minimum_required(VERSION 3.18)
project(clraster VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# The oracle and the kernels' float sequences are compared bit for bit: never contract a*b+c.
add_compile_options(-Wall -Wextra -ffp-contract=off)

option(CLRASTER_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CLRASTER_FUZZ "Build the libFuzzer target fuzz/fuzz_scene_loader (clang)" OFF)
option(CLRASTER_PYTHON "Build the Python module (python/; needs nanobind in Python_EXECUTABLE's environment)" OFF)
if(CLRASTER_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CLRASTER_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenCL REQUIRED)
find_package(OpenCLHeaders QUIET)
find_package(OpenCLHeadersCpp QUIET)
find_package(glm REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(Threads REQUIRED)
# Debian 12's OpenImageIOConfig.cmake references files and packages it does not install (and
# fails hard even when QUIET), so OpenImageIO is found through its pkg-config file.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
# PNG output: libspng (Debian ships no CMake package file for it, only pkg-config).
pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET spng)
find_package(nlohmann_json 3 REQUIRED)

# Kernels are embedded into the binary at build time (embedded_kernels.cpp is generated in the build tree),
# so the CLI runs from any directory.
set(KERNEL_FILES
  kernels/clraster_types.h
  kernels/raster_common.cl
  kernels/texture_sampling.cl
  kernels/lighting.cl
  kernels/surface.cl
  kernels/vertex_transform.cl
  kernels/setup_triangles.cl
  kernels/setup_attributes.cl
  kernels/rasterize_lines.cl
  kernels/rasterize_atomic.cl
  kernels/rasterize_binned.cl
  kernels/shade_pixels.cl
  kernels/shade_spans.cl
  kernels/frame_buffer.cl)
list(TRANSFORM KERNEL_FILES PREPEND ${CMAKE_SOURCE_DIR}/ OUTPUT_VARIABLE KERNEL_PATHS)
string(REPLACE ";" "|" KERNEL_PATH_LIST "${KERNEL_PATHS}")
set(EMBEDDED_KERNELS ${CMAKE_BINARY_DIR}/embedded_kernels.cpp)
add_custom_command(
  OUTPUT ${EMBEDDED_KERNELS}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${EMBEDDED_KERNELS} "-DINPUTS=${KERNEL_PATH_LIST}"
          -P ${CMAKE_SOURCE_DIR}/scripts/embed_kernels.cmake
  DEPENDS ${KERNEL_PATHS} ${CMAKE_SOURCE_DIR}/scripts/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernels" VERBATIM)

file(GLOB LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/host/*/*.cpp)
list(FILTER LIB_SOURCES EXCLUDE REGEX "/host/(cli|api)/|/host/output/oiio_plugin.cpp$")
add_library(clraster_lib STATIC ${LIB_SOURCES} ${EMBEDDED_KERNELS})
# Position-independent: linked into libclraster.so and the Python module as well as the CLI.
set_target_properties(clraster_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(clraster_lib PUBLIC ${CMAKE_SOURCE_DIR}/host ${CMAKE_SOURCE_DIR}/kernels)
target_compile_definitions(clraster_lib PUBLIC CLRASTER_VERSION="${PROJECT_VERSION}")
target_link_libraries(clraster_lib PUBLIC OpenCL::OpenCL glm::glm TinyGLTF::TinyGLTF PkgConfig::SPNG
                      Threads::Threads nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
# OpenImageIO (every output format but PNG) is a plugin the library opens on first use: linked in,
# its few hundred shared libraries would slow the start of every process. It sits beside the
# binaries in the build tree; the library also looks where the build put it.
add_library(clraster_oiio MODULE ${CMAKE_SOURCE_DIR}/host/output/oiio_plugin.cpp)
target_include_directories(clraster_oiio PRIVATE ${CMAKE_SOURCE_DIR}/host)
target_link_libraries(clraster_oiio PRIVATE PkgConfig::OIIO)
set_target_properties(clraster_oiio PROPERTIES OUTPUT_NAME clraster-oiio PREFIX lib
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
set_source_files_properties(${CMAKE_SOURCE_DIR}/host/output/image_output.cpp PROPERTIES
                            COMPILE_DEFINITIONS CLRASTER_OIIO_PLUGIN_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(clraster_lib clraster_oiio)
if(TARGET OpenCL::HeadersCpp)
  target_link_libraries(clraster_lib PUBLIC OpenCL::HeadersCpp)
endif()

# The commands' definitions are a library of their own, so the tests can walk the CLI11 app
# (every option of every command in its --help).
find_package(CLI11 CONFIG REQUIRED)
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/host/cli/*.cpp)
list(FILTER CLI_SOURCES EXCLUDE REGEX "/host/cli/main.cpp$")
add_library(clraster_cli STATIC ${CLI_SOURCES})
target_link_libraries(clraster_cli PUBLIC clraster_lib CLI11::CLI11)
add_executable(clraster ${CMAKE_SOURCE_DIR}/host/cli/main.cpp)
if(CLRASTER_FUZZ)
  add_subdirectory(fuzz)
endif()
target_link_libraries(clraster PRIVATE clraster_cli)

enable_testing()
find_package(Catch2 REQUIRED)
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
add_executable(clraster_tests ${TEST_SOURCES})
target_link_libraries(clraster_tests PRIVATE clraster_cli Catch2::Catch2 PkgConfig::OIIO)
target_compile_definitions(clraster_tests PRIVATE
  CLRASTER_SOURCE_DIR="${CMAKE_SOURCE_DIR}" CLRASTER_BINARY="$<TARGET_FILE:clraster>")
add_dependencies(clraster_tests clraster)
include(Catch)
catch_discover_tests(clraster_tests PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

# The Slurm tests: share arithmetic and merge-reports (slurm.units), and scripts/slurm-render on a
# one-node cluster that the tests start and stop themselves (slurm.cluster, hidden from the
# discovered tests; skipped, exit 77, where Slurm, MUNGE or root rights are missing).
add_test(NAME slurm.units COMMAND clraster_tests "[slurm]")
add_test(NAME slurm.cluster
         COMMAND sh -c "\"$0\" available || exit 77; exec \"$1\" \"[slurm-cluster]\""
                 ${CMAKE_SOURCE_DIR}/scripts/slurm-cluster $<TARGET_FILE:clraster_tests>)
set_tests_properties(slurm.units PROPERTIES LABELS slurm TIMEOUT 120)
set_tests_properties(slurm.cluster PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 400 COST 5000)

# The kernel-level tests once per OpenCL device. Each entry runs the Catch tags below
# with CLRASTER_TEST_DEVICE selecting the device; `ctest -L device` runs them all, `ctest -L
# oclgrind` (or pocl-basic, pocl-pthread) one. Another device (an NVIDIA GPU through its ICD)
# needs no code change: add a name substring of it to CLRASTER_TEST_DEVICES.
set(CLRASTER_DEVICE_TEST_TAGS "[pipeline]" "[oracle]" "[devices]"
    CACHE STRING "Catch tags of the tests run on every device")
set(CLRASTER_TEST_DEVICES "pthread" "basic" "oclgrind"
    CACHE STRING "Device name substrings with their own test entry (oclgrind runs under its checks)")
string(REPLACE ";" "," device_test_spec "${CLRASTER_DEVICE_TEST_TAGS}")
# PoCL shows only its pthread device unless POCL_DEVICES asks for more.
set(pocl_devices "POCL_DEVICES=basic pthread")

# Debian does not register Oclgrind as an ICD: a vendors folder in the build tree holds its .icd
# and copies of the system's, so the Oclgrind entry sees every other device too.
find_file(OCLGRIND_ICD_LIBRARY liboclgrind-rt-icd.so PATHS /usr/lib/oclgrind /usr/local/lib /usr/lib
          PATH_SUFFIXES oclgrind NO_DEFAULT_PATH)
set(oclgrind_vendors ${CMAKE_BINARY_DIR}/oclgrind-icd)
if(OCLGRIND_ICD_LIBRARY)
  file(REMOVE_RECURSE ${oclgrind_vendors})
  file(WRITE ${oclgrind_vendors}/oclgrind.icd "${OCLGRIND_ICD_LIBRARY}\n")
  file(GLOB system_icds /etc/OpenCL/vendors/*.icd)
  foreach(icd ${system_icds})
    file(COPY ${icd} DESTINATION ${oclgrind_vendors})
  endforeach()
endif()

foreach(device ${CLRASTER_TEST_DEVICES})
  string(TOLOWER "${device}" device_lower)
  string(MAKE_C_IDENTIFIER "${device_lower}" device_id)
  if(device_lower STREQUAL "oclgrind")
    if(NOT OCLGRIND_ICD_LIBRARY)
      message(STATUS "oclgrind not installed (no liboclgrind-rt-icd.so): no Oclgrind test entry")
      continue()
    endif()
    # Tests that provoke OpenCL errors on purpose are left out: Oclgrind's API check reports them.
    add_test(NAME device.oclgrind
             COMMAND ${CMAKE_SOURCE_DIR}/scripts/oclgrind-check $<TARGET_FILE:clraster_tests>
                     "${device_test_spec}~[cl-errors]")
    set_tests_properties(device.oclgrind PROPERTIES
      ENVIRONMENT "OCL_ICD_VENDORS=${oclgrind_vendors};CLRASTER_TEST_DEVICE=oclgrind;${pocl_devices}"
      LABELS "device;oclgrind" TIMEOUT 1500 COST 10000)  # the longest test: start it first
  else()
    set(name device.${device_id})
    set(label ${device_id})
    if(device_lower STREQUAL "pthread" OR device_lower STREQUAL "basic")
      set(name device.pocl-${device_id})
      set(label pocl-${device_id})
    endif()
    add_test(NAME ${name} COMMAND clraster_tests "${device_test_spec}")
    set_tests_properties(${name} PROPERTIES
      ENVIRONMENT "CLRASTER_TEST_DEVICE=${device};${pocl_devices}" LABELS "device;${label}" TIMEOUT 300
      SKIP_RETURN_CODE 77)
  endif()
endforeach()
add_subdirectory(bench)

# The installed C++ library (include/clraster/, host/api/) and the Python module (python/).
add_subdirectory(host/api)
if(CLRASTER_PYTHON)
  add_subdirectory(python)
endif()
