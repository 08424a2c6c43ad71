# The LAMMPS plugin of octocell: pair_style lj/cut/octocell, loaded with `plugin load`.
# Built against an installed octocell package and the headers of a LAMMPS with the PLUGIN
# package, for example the Python wheel `lammps` (whose MPI is MPICH's ABI):
#   cmake -S lammps_plugin -B build/plugin -DCMAKE_PREFIX_PATH=<octocell prefix> \
#         -DPython3_EXECUTABLE=<the python that has the lammps wheel> -DMPI_CXX_COMPILER=mpicxx.mpich
#   cmake --build build/plugin
# or -DLAMMPS_INCLUDE_DIR=<folder of pair.h> for another LAMMPS. (The wheel 2025.7.22.4.0 ships a
# LAMMPSConfig.cmake whose imported files point one folder above the package: find_package(LAMMPS)
# fails on it, so the headers are found here from the Python module.)
cmake_minimum_required(VERSION 3.18)
project(octocell_lammps LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
endif()
find_package(octocell 0.2 REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)
if(NOT LAMMPS_INCLUDE_DIR)
    find_package(Python3 REQUIRED COMPONENTS Interpreter)
    execute_process(
        COMMAND "${Python3_EXECUTABLE}" -c "import lammps, os; print(os.path.dirname(lammps.__file__))"
        OUTPUT_VARIABLE lammps_module OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE no_module)
    if(no_module)
        message(FATAL_ERROR "${Python3_EXECUTABLE} has no lammps module: pip install lammps, or give -DLAMMPS_INCLUDE_DIR")
    endif()
    set(LAMMPS_INCLUDE_DIR "${lammps_module}/include/lammps")
endif()
if(NOT EXISTS "${LAMMPS_INCLUDE_DIR}/pair.h")
    message(FATAL_ERROR "no pair.h in ${LAMMPS_INCLUDE_DIR}: LAMMPS's headers are needed")
endif()
message(STATUS "LAMMPS headers: ${LAMMPS_INCLUDE_DIR}")
add_library(octocell_lammps MODULE octocell_plugin.cpp pair_lj_cut_octocell.cpp)
target_compile_features(octocell_lammps PRIVATE cxx_std_17)
# The plugin resolves LAMMPS's and MPI's symbols from the process that loads it (lmp or
# liblammps): it takes their headers, and LAMMPS's integer sizes (LAMMPS_SMALLBIG, its default).
target_include_directories(octocell_lammps PRIVATE "${LAMMPS_INCLUDE_DIR}" ${MPI_CXX_INCLUDE_DIRS})
target_compile_definitions(octocell_lammps PRIVATE LAMMPS_SMALLBIG)
# The same bits from every SIMD build of the force loop (see row_forces).
target_compile_options(octocell_lammps PRIVATE -ffp-contract=off)
target_link_libraries(octocell_lammps PRIVATE octocell::octocell)
set_target_properties(octocell_lammps PROPERTIES PREFIX "" OUTPUT_NAME "octocellplugin"
    CXX_VISIBILITY_PRESET hidden INSTALL_RPATH_USE_LINK_PATH ON)
install(TARGETS octocell_lammps LIBRARY DESTINATION lib/lammps/plugins)
