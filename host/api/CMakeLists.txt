# The installed library: libclraster (shared; the pipeline, kernels and every dependency linked
# in privately, only the public API of include/clraster/ exported), its CMake package
# (clraster::clraster) and pkg-config file, and the test that builds examples/ against an install.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The API's objects, shared by libclraster and the Python module (compiled once for both).
add_library(clraster_api_objects OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/clraster_api.cpp
                                        ${CMAKE_CURRENT_SOURCE_DIR}/stages_api.cpp)
set_target_properties(clraster_api_objects PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                                                      VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(clraster_api_objects PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>)
target_link_libraries(clraster_api_objects PUBLIC clraster_lib)

add_library(clraster_shared SHARED $<TARGET_OBJECTS:clraster_api_objects>)
add_library(clraster::clraster ALIAS clraster_shared)
set_target_properties(clraster_shared PROPERTIES
  OUTPUT_NAME clraster EXPORT_NAME clraster VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(clraster_shared PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(clraster_shared INTERFACE cxx_std_17)
# The static pipeline's symbols stay inside the library: users see clraster:: only.
target_link_libraries(clraster_shared PRIVATE clraster_lib "-Wl,--exclude-libs,ALL")

if(NOT SKBUILD)
  install(TARGETS clraster_shared EXPORT clrasterTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT clraster
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT clraster
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/clraster DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          COMPONENT clraster)
  set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/clraster)
  install(EXPORT clrasterTargets NAMESPACE clraster:: DESTINATION ${config_dir} COMPONENT clraster)
  configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/clrasterConfig.cmake.in
                                ${CMAKE_CURRENT_BINARY_DIR}/clrasterConfig.cmake INSTALL_DESTINATION ${config_dir})
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/clrasterConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/clrasterConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/clrasterConfigVersion.cmake
          DESTINATION ${config_dir} COMPONENT clraster)
  # Relocatable: the prefix is found from where the .pc file lies, so an install anywhere works.
  file(RELATIVE_PATH pc_to_prefix /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/clraster.pc.in ${CMAKE_CURRENT_BINARY_DIR}/clraster.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/clraster.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig
          COMPONENT clraster)

  # The public API as a linked program sees it, against the oracle (tests/api/).
  add_executable(clraster_api_tests ${CMAKE_SOURCE_DIR}/tests/api/test_public_api.cpp)
  target_link_libraries(clraster_api_tests PRIVATE clraster_shared clraster_lib Catch2::Catch2)
  target_compile_definitions(clraster_api_tests PRIVATE CLRASTER_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_test(NAME api.public COMMAND clraster_api_tests)
  set_tests_properties(api.public PROPERTIES LABELS api SKIP_RETURN_CODE 77 TIMEOUT 300)

  # examples/render_scene built against `cmake --install` into a temporary prefix, through
  # find_package and through pkg-config, and its image compared with `clraster render`'s.
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME api.installed_package
             COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                     -DWORK_DIR=${CMAKE_BINARY_DIR}/installed-package-test -DCLI=$<TARGET_FILE:clraster>
                     -DPYTHON=${Python3_EXECUTABLE} -DGENERATOR=${CMAKE_GENERATOR}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/test_installed_package.cmake)
    set_tests_properties(api.installed_package PROPERTIES LABELS api TIMEOUT 600)
  else()
    message(STATUS "no python3: no api.installed_package test (it compares images with a Python script)")
  endif()
endif()
