# LAMMPS with octocell as its neighbour list through `fix external`, on the installed packages:
#   cmake -S examples/lammps -B build/lammps -DCMAKE_PREFIX_PATH="$HOME/.local"
#   cmake --build build/lammps
#   mpirun -np 2 build/lammps/lammps_octocell check
cmake_minimum_required(VERSION 3.18)
project(lammps_octocell LANGUAGES C CXX)
if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
endif()
find_package(octocell 0.2 REQUIRED)
find_package(LAMMPS REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)
add_executable(lammps_octocell lammps_octocell.cpp)
target_compile_features(lammps_octocell PRIVATE cxx_std_17)
# LAMMPS_LIB_MPI: the library interface with an MPI communicator.
target_compile_definitions(lammps_octocell PRIVATE LAMMPS_LIB_MPI)
target_link_libraries(lammps_octocell PRIVATE octocell::octocell LAMMPS::lammps MPI::MPI_CXX)
