# ctest api.installed_package: `cmake --install` into a temporary prefix, then examples/render_scene
# built against it twice (find_package(clraster), and pkg-config's clraster.pc), each run on a
# bundled scene and its image compared pixel for pixel with `clraster render`'s PNG. Also checks
# that the installed headers include no OpenCL, GLM or tinygltf header and that the library
# exports nothing but the clraster:: API.
#   cmake -DBUILD_DIR= -DSOURCE_DIR= -DWORK_DIR= -DCLI= -DPYTHON= -DGENERATOR= -P test_installed_package.cmake
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "failed (${status}): ${ARGN}\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} --component clraster)

file(GLOB_RECURSE headers ${prefix}/include/*)
foreach(header ${headers})
  file(STRINGS ${header} private_includes REGEX "#include *[<\"](CL/|glm/|tiny_gltf|OpenImageIO|spng)")
  if(private_includes)
    message(FATAL_ERROR "${header} includes a private dependency: ${private_includes}")
  endif()
endforeach()
file(GLOB_RECURSE library ${prefix}/lib*/libclraster.so)
if(NOT library)
  message(FATAL_ERROR "no libclraster.so under ${prefix}")
endif()
find_program(NM nm)
if(NM)
  run(${NM} -DC --defined-only ${library})
  string(REGEX MATCHALL "[^\n]+" symbols "${run_output}")
  set(foreign)
  foreach(symbol ${symbols})
    # The API, and what the compiler emits for its classes (typeinfo, vtables) and for std::.
    if(NOT symbol MATCHES "clraster::|std::|__gnu_cxx|^[0-9a-f]+ [A-Za-z] _(init|fini|edata|end|_bss_start)$")
      list(APPEND foreign "${symbol}")
    endif()
  endforeach()
  if(foreign)
    list(SUBLIST foreign 0 10 first)
    message(FATAL_ERROR "libclraster exports symbols beyond its API, e.g.:\n${first}")
  endif()
endif()

set(scene ${SOURCE_DIR}/scenes/Duck/Duck.gltf)
run(${CLI} render ${scene} -o ${WORK_DIR}/cli.png --width 160 --height 120)

run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/render_scene -B ${WORK_DIR}/build -G ${GENERATOR}
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/render_scene ${scene} ${WORK_DIR}/example.pam 160 120)
message(STATUS "find_package build: ${run_output}")
if(NOT run_output MATCHES " pixels covered")
  message(FATAL_ERROR "render_scene printed no summary")
endif()

find_program(PKG_CONFIG pkg-config)
find_program(CXX NAMES c++ g++)
set(images ${WORK_DIR}/example.pam)
if(PKG_CONFIG AND CXX)
  file(GLOB_RECURSE pc_file ${prefix}/clraster.pc)
  get_filename_component(pc_dir "${pc_file}" DIRECTORY)
  set(ENV{PKG_CONFIG_PATH} ${pc_dir})
  run(${PKG_CONFIG} --cflags --libs clraster)
  separate_arguments(flags UNIX_COMMAND "${run_output}")
  get_filename_component(libdir ${library} DIRECTORY)
  run(${CXX} -std=c++17 ${SOURCE_DIR}/examples/render_scene/main.cpp ${flags} -Wl,-rpath,${libdir}
      -o ${WORK_DIR}/render_scene_pkgconfig)
  run(${WORK_DIR}/render_scene_pkgconfig ${scene} ${WORK_DIR}/example-pkgconfig.pam 160 120)
  list(APPEND images ${WORK_DIR}/example-pkgconfig.pam)
else()
  message(STATUS "no pkg-config or c++: the pkg-config build is not tried")
endif()

run(${PYTHON} ${SOURCE_DIR}/python/tests/image_files.py ${WORK_DIR}/cli.png ${images})
message(STATUS "${run_output}")
