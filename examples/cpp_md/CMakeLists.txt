# A minimal MD loop on the installed octocell package:
#   cmake -S examples/cpp_md -B build/cpp_md -DCMAKE_PREFIX_PATH="$HOME/.local"
#   cmake --build build/cpp_md && build/cpp_md/octocell_md
cmake_minimum_required(VERSION 3.18)
project(octocell_md LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
endif()
find_package(octocell 0.2 REQUIRED)
add_executable(octocell_md md.cpp)
target_compile_features(octocell_md PRIVATE cxx_std_17)
target_link_libraries(octocell_md PRIVATE octocell::octocell)
# The same program linked statically against liboctocell.a.
add_executable(octocell_md_static md.cpp)
target_compile_features(octocell_md_static PRIVATE cxx_std_17)
target_link_libraries(octocell_md_static PRIVATE octocell::octocell_static)
