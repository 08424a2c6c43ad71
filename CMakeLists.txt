# Installable C package of octocell around the cargo build of c_api/:
#   cmake -S . -B build/cmake -DCMAKE_INSTALL_PREFIX="$HOME/.local"
#   cmake --build build/cmake
#   cmake --install build/cmake
# installs liboctocell (shared and static), octocell.h, octocell.pc and octocellConfig.cmake
# (targets octocell::octocell and octocell::octocell_static).
cmake_minimum_required(VERSION 3.18)
# The version is the crate's, read from the workspace manifest.
file(STRINGS Cargo.toml _version REGEX "^version = \"[0-9.]+\"" LIMIT_COUNT 1)
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" _version "${_version}")
project(octocell VERSION ${_version} LANGUAGES C)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_program(CARGO cargo HINTS "$ENV{HOME}/.cargo/bin" REQUIRED)
set(OCTOCELL_CARGO_TARGET_DIR "${CMAKE_BINARY_DIR}/cargo" CACHE PATH "cargo's target directory")
set(built "${OCTOCELL_CARGO_TARGET_DIR}/release")
# cargo decides what to rebuild, so it runs on every build.
add_custom_target(octocell_cargo ALL
    COMMAND "${CARGO}" build --release --locked -p octocell-c --target-dir "${OCTOCELL_CARGO_TARGET_DIR}"
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
    BYPRODUCTS "${built}/liboctocell.so" "${built}/liboctocell.a"
    COMMENT "cargo build --release -p octocell-c"
    USES_TERMINAL)

# The shared library has no soname (cargo's cdylib): programs record `liboctocell.so`, and the
# package version (octocellConfigVersion.cmake, octocell.pc) says which ABI it is.
install(FILES "${built}/liboctocell.so" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(FILES "${built}/liboctocell.a" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(FILES include/octocell.h DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")

# What a static link needs besides liboctocell.a (Rust's standard library on Linux).
set(OCTOCELL_STATIC_LIBS "-lpthread -ldl -lm")
configure_file(cmake/octocell.pc.in octocell.pc @ONLY)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/octocell.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")

configure_package_config_file(cmake/octocellConfig.cmake.in octocellConfig.cmake
    INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/octocell"
    PATH_VARS CMAKE_INSTALL_INCLUDEDIR CMAKE_INSTALL_LIBDIR)
write_basic_package_version_file(octocellConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/octocellConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/octocellConfigVersion.cmake"
    DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/octocell")
