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
# Cargo's own target folder by default, so that a `cargo build --release -p octocell-c` done
# before (or after) is the same build, not a second one.
if(DEFINED ENV{CARGO_TARGET_DIR})
    set(_default_target "$ENV{CARGO_TARGET_DIR}")
else()
    set(_default_target "${CMAKE_CURRENT_SOURCE_DIR}/target")
endif()
set(OCTOCELL_CARGO_TARGET_DIR "${_default_target}" CACHE PATH "cargo's target directory")
set(built "${OCTOCELL_CARGO_TARGET_DIR}/release")
set(shared_name "${CMAKE_SHARED_LIBRARY_PREFIX}octocell${CMAKE_SHARED_LIBRARY_SUFFIX}")
set(static_name "${CMAKE_STATIC_LIBRARY_PREFIX}octocell${CMAKE_STATIC_LIBRARY_SUFFIX}")
# cargo decides what to rebuild, so it runs on every build.
add_custom_target(octocell_cargo ALL
    COMMAND "${CARGO}" build --release --locked -p octocell-c --target-dir "${OCTOCELL_CARGO_TARGET_DIR}"
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
    BYPRODUCTS "${built}/${shared_name}" "${built}/${static_name}"
    COMMENT "cargo build --release -p octocell-c"
    USES_TERMINAL)

# The soname follows the ABI (c_api/build.rs): liboctocell.so.0.MINOR before 1.0, then
# liboctocell.so.MAJOR. Installed as the usual chain: liboctocell.so -> soname -> the file.
if(PROJECT_VERSION_MAJOR EQUAL 0)
    set(OCTOCELL_SOVERSION "0.${PROJECT_VERSION_MINOR}")
else()
    set(OCTOCELL_SOVERSION "${PROJECT_VERSION_MAJOR}")
endif()
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
    set(OCTOCELL_SONAME "${shared_name}.${OCTOCELL_SOVERSION}")
    set(OCTOCELL_SHARED_FILE "${shared_name}.${PROJECT_VERSION}")
    install(FILES "${built}/${shared_name}" DESTINATION "${CMAKE_INSTALL_LIBDIR}" RENAME "${OCTOCELL_SHARED_FILE}")
    install(CODE "
        set(dir \"\$ENV{DESTDIR}${CMAKE_INSTALL_FULL_LIBDIR}\")
        execute_process(COMMAND \"${CMAKE_COMMAND}\" -E create_symlink ${OCTOCELL_SHARED_FILE} \"\${dir}/${OCTOCELL_SONAME}\")
        execute_process(COMMAND \"${CMAKE_COMMAND}\" -E create_symlink ${OCTOCELL_SONAME} \"\${dir}/${shared_name}\")")
else()
    set(OCTOCELL_SONAME "${shared_name}")
    set(OCTOCELL_SHARED_FILE "${shared_name}")
    install(FILES "${built}/${shared_name}" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
endif()
install(FILES "${built}/${static_name}" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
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
