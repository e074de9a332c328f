# dracostem: builds the Rust library and CLI with cargo, exposes the imported target
# DracoStem::dracostem, installs the library (with SONAME links), header, CLI, CMake
# package files and pkg-config file, and runs the C/C++ tests with ctest.
cmake_minimum_required(VERSION 3.16)

# The version comes from Cargo.toml, the single source of truth.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml" _dracostem_version_line
     REGEX "^version = \"[0-9]+\\.[0-9]+\\.[0-9]+\"" LIMIT_COUNT 1)
string(REGEX REPLACE "^version = \"([0-9.]+)\"" "\\1" DRACOSTEM_VERSION "${_dracostem_version_line}")

project(DracoStem VERSION ${DRACOSTEM_VERSION} LANGUAGES C CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(DRACOSTEM_BUILD_TESTS "Build the C/C++ tests (ctest)" ON)
option(DRACOSTEM_REQUIRE_COMPARATORS
       "Fail at configure time when a comparator library (CGAL) is missing instead of warning" OFF)
set(DRACOSTEM_CARGO_TARGET_DIR "${CMAKE_BINARY_DIR}/cargo" CACHE PATH
    "cargo --target-dir for the release build (pass the crate's target/ to share a build)")
find_program(DRACOSTEM_CARGO_EXECUTABLE cargo HINTS "$ENV{HOME}/.cargo/bin" REQUIRED)

# cargo-c's soname rule: 0.y.z -> 0.y, x.y.z -> x.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(DRACOSTEM_ABI_VERSION "0.${PROJECT_VERSION_MINOR}")
else()
  set(DRACOSTEM_ABI_VERSION "${PROJECT_VERSION_MAJOR}")
endif()
set(DRACOSTEM_SONAME "libdracostem.so.${DRACOSTEM_ABI_VERSION}")
set(DRACOSTEM_REAL_NAME "libdracostem.so.${PROJECT_VERSION}")

set(_cargo_out "${DRACOSTEM_CARGO_TARGET_DIR}/release")
set(_cargo_targets --lib --bin dracostem)
set(_cargo_byproducts "${_cargo_out}/libdracostem.so" "${_cargo_out}/dracostem")
# The comparison harness (cpp_tests/comparators) runs a cargo-built example.
if(DRACOSTEM_BUILD_TESTS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/cpp_tests/comparators/CMakeLists.txt"
   AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/examples/delaunay_xyz.rs")
  list(APPEND _cargo_targets --example delaunay_xyz)
  set(DRACOSTEM_DELAUNAY_XYZ "${_cargo_out}/examples/delaunay_xyz")
  list(APPEND _cargo_byproducts "${DRACOSTEM_DELAUNAY_XYZ}")
endif()
set(DRACOSTEM_LIB_DIR "${CMAKE_BINARY_DIR}/lib")
set(DRACOSTEM_LIBRARY "${DRACOSTEM_LIB_DIR}/${DRACOSTEM_REAL_NAME}")
set(DRACOSTEM_CLI_EXECUTABLE "${_cargo_out}/dracostem")

# cargo tracks its own dependencies, so it runs on every build and does nothing when
# up to date; the library is then staged under build/lib with its SONAME links.
add_custom_target(dracostem_cargo ALL
  COMMAND "${DRACOSTEM_CARGO_EXECUTABLE}" build --release --locked
          --target-dir "${DRACOSTEM_CARGO_TARGET_DIR}" ${_cargo_targets}
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${DRACOSTEM_LIB_DIR}"
  COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${_cargo_out}/libdracostem.so" "${DRACOSTEM_LIBRARY}"
  COMMAND "${CMAKE_COMMAND}" -E create_symlink "${DRACOSTEM_REAL_NAME}" "${DRACOSTEM_LIB_DIR}/${DRACOSTEM_SONAME}"
  COMMAND "${CMAKE_COMMAND}" -E create_symlink "${DRACOSTEM_SONAME}" "${DRACOSTEM_LIB_DIR}/libdracostem.so"
  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
  BYPRODUCTS ${_cargo_byproducts} "${DRACOSTEM_LIBRARY}"
             "${DRACOSTEM_LIB_DIR}/${DRACOSTEM_SONAME}" "${DRACOSTEM_LIB_DIR}/libdracostem.so"
  COMMENT "cargo build --release (libdracostem, dracostem CLI)"
  USES_TERMINAL
  VERBATIM)

add_library(DracoStem::dracostem SHARED IMPORTED GLOBAL)
set_target_properties(DracoStem::dracostem PROPERTIES
  IMPORTED_LOCATION "${DRACOSTEM_LIBRARY}"
  IMPORTED_SONAME "${DRACOSTEM_SONAME}"
  INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/include")
add_dependencies(DracoStem::dracostem dracostem_cargo)

# ---- install ----------------------------------------------------------------------
install(FILES "${DRACOSTEM_LIBRARY}" "${DRACOSTEM_LIB_DIR}/${DRACOSTEM_SONAME}"
              "${DRACOSTEM_LIB_DIR}/libdracostem.so"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ
                    OWNER_EXECUTE GROUP_EXECUTE WORLD_EXECUTE)
install(PROGRAMS "${DRACOSTEM_CLI_EXECUTABLE}" DESTINATION "${CMAKE_INSTALL_BINDIR}")
install(FILES include/dracostem.h DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")

set(DRACOSTEM_INSTALL_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
set(DRACOSTEM_INSTALL_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
set(DRACOSTEM_INSTALL_BINDIR "${CMAKE_INSTALL_BINDIR}")
set(_cmake_dir "${CMAKE_INSTALL_LIBDIR}/cmake/DracoStem")
configure_package_config_file(cmake/DracoStemConfig.cmake.in
  "${CMAKE_BINARY_DIR}/DracoStemConfig.cmake"
  INSTALL_DESTINATION "${_cmake_dir}"
  PATH_VARS DRACOSTEM_INSTALL_LIBDIR DRACOSTEM_INSTALL_INCLUDEDIR DRACOSTEM_INSTALL_BINDIR)
write_basic_package_version_file("${CMAKE_BINARY_DIR}/DracoStemConfigVersion.cmake"
  VERSION "${PROJECT_VERSION}" COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_BINARY_DIR}/DracoStemConfig.cmake"
              "${CMAKE_BINARY_DIR}/DracoStemConfigVersion.cmake"
        DESTINATION "${_cmake_dir}")

# pkg-config: prefix computed from the .pc file's own location (relocatable).
file(RELATIVE_PATH DRACOSTEM_PC_TO_PREFIX "/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/")
string(REGEX REPLACE "/$" "" DRACOSTEM_PC_TO_PREFIX "${DRACOSTEM_PC_TO_PREFIX}")
configure_file(cmake/dracostem.pc.in "${CMAKE_BINARY_DIR}/dracostem.pc" @ONLY)
install(FILES "${CMAKE_BINARY_DIR}/dracostem.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")

# ---- tests ------------------------------------------------------------------------
if(DRACOSTEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(cpp_tests)
endif()
