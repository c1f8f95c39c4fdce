# An application built against an installed clraster:
#   cmake -S examples/render_scene -B build-example -DCMAKE_PREFIX_PATH=/where/clraster/is/installed
#   cmake --build build-example && build-example/render_scene scenes/Duck/Duck.gltf duck.pam
cmake_minimum_required(VERSION 3.18)
project(render_scene LANGUAGES CXX)

find_package(clraster 0.1 REQUIRED)
add_executable(render_scene main.cpp)
target_link_libraries(render_scene clraster::clraster)
