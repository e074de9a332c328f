# C and C++ tests of the C API, header hygiene, and the install-tree consumer test.
set(_strict_c -Wall -Wextra -Wpedantic -Werror)

function(dracostem_c_test name source)
  add_executable(${name} ${source})
  set_target_properties(${name} PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_options(${name} PRIVATE ${_strict_c})
  target_link_libraries(${name} PRIVATE DracoStem::dracostem)
  add_test(NAME ${name} COMMAND ${name} ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS capi TIMEOUT 120)
endfunction()

function(dracostem_cxx_test name source)
  add_executable(${name} ${source})
  set_target_properties(${name} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  target_compile_options(${name} PRIVATE ${_strict_c})
  target_link_libraries(${name} PRIVATE DracoStem::dracostem)
  add_test(NAME ${name} COMMAND ${name} ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS capi TIMEOUT 120)
endfunction()

# API tests.
dracostem_c_test(capi_c test_capi.c "${CMAKE_CURRENT_BINARY_DIR}")
dracostem_cxx_test(capi_cpp test_capi.cpp)

# Header hygiene: the header alone as C11 and as C++17, and twice in one translation unit.
dracostem_c_test(header_alone_c11 header_alone.c)
dracostem_cxx_test(header_alone_cpp17 header_alone.cpp)
dracostem_c_test(header_twice_c11 header_twice.c)
dracostem_cxx_test(header_twice_cpp17 header_twice.cpp)

# The library carries its SONAME.
find_program(READELF_EXECUTABLE readelf)
if(READELF_EXECUTABLE)
  add_test(NAME library_soname COMMAND "${READELF_EXECUTABLE}" -d "${DRACOSTEM_LIBRARY}")
  set_tests_properties(library_soname PROPERTIES LABELS install
    PASS_REGULAR_EXPRESSION "SONAME[^\n]*\\[${DRACOSTEM_SONAME}\\]")
endif()

# ---- install-tree consumer: install into a stage, find_package(DracoStem 0.1) there ----
set(_stage "${CMAKE_BINARY_DIR}/stage")
set(_consumer_build "${CMAKE_BINARY_DIR}/consumer-build")
add_test(NAME install_stage
  COMMAND "${CMAKE_COMMAND}" -E rm -rf "${_stage}" "${_consumer_build}" "${_consumer_build}-0.2")
add_test(NAME install_run
  COMMAND "${CMAKE_COMMAND}" --install "${CMAKE_BINARY_DIR}" --prefix "${_stage}")
add_test(NAME consumer_configure
  COMMAND "${CMAKE_COMMAND}" -S "${CMAKE_CURRENT_SOURCE_DIR}/consumer" -B "${_consumer_build}"
          -G "${CMAKE_GENERATOR}" "-DCMAKE_PREFIX_PATH=${_stage}"
          "-DCMAKE_C_COMPILER=${CMAKE_C_COMPILER}" "-DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}"
          -DCMAKE_BUILD_TYPE=Release)
add_test(NAME consumer_build COMMAND "${CMAKE_COMMAND}" --build "${_consumer_build}")
add_test(NAME consumer_run COMMAND "${_consumer_build}/consumer")
add_test(NAME consumer_pkg_config
  COMMAND "${CMAKE_COMMAND}" -E env "PKG_CONFIG_PATH=${_stage}/${CMAKE_INSTALL_LIBDIR}/pkgconfig"
          pkg-config --libs --cflags "dracostem >= 0.1")
set_tests_properties(install_stage PROPERTIES FIXTURES_SETUP stage_clean)
set_tests_properties(install_run PROPERTIES FIXTURES_SETUP stage FIXTURES_REQUIRED stage_clean)
set_tests_properties(consumer_configure PROPERTIES FIXTURES_REQUIRED stage FIXTURES_SETUP consumer_cfg)
set_tests_properties(consumer_build PROPERTIES FIXTURES_REQUIRED consumer_cfg FIXTURES_SETUP consumer_bin)
set_tests_properties(consumer_run PROPERTIES FIXTURES_REQUIRED consumer_bin
  PASS_REGULAR_EXPRESSION "consumer: dracostem ${PROJECT_VERSION}, 2 cells")
set_tests_properties(consumer_pkg_config PROPERTIES FIXTURES_REQUIRED stage
  PASS_REGULAR_EXPRESSION "-I[^\n]*stage[^\n]*/include[^\n]*-ldracostem")
set_tests_properties(install_stage install_run consumer_configure consumer_build consumer_run
  consumer_pkg_config PROPERTIES LABELS install RESOURCE_LOCK stage TIMEOUT 300)
# SameMinorVersion: asking for 0.2 must be refused.
add_test(NAME consumer_rejects_other_minor
  COMMAND "${CMAKE_COMMAND}" -S "${CMAKE_CURRENT_SOURCE_DIR}/consumer" -B "${_consumer_build}-0.2"
          -G "${CMAKE_GENERATOR}" "-DCMAKE_PREFIX_PATH=${_stage}" -DDRACOSTEM_REQUIRED_VERSION=0.2)
set_tests_properties(consumer_rejects_other_minor PROPERTIES FIXTURES_REQUIRED stage
  LABELS install RESOURCE_LOCK stage
  TIMEOUT 120 PASS_REGULAR_EXPRESSION "DracoStemConfig.cmake, version: ${PROJECT_VERSION}")
if(READELF_EXECUTABLE)
  # The consumer records the SONAME (not a build path) and finds the library by RUNPATH.
  add_test(NAME consumer_needed_soname COMMAND "${READELF_EXECUTABLE}" -d "${_consumer_build}/consumer")
  set_tests_properties(consumer_needed_soname PROPERTIES FIXTURES_REQUIRED consumer_bin
    LABELS install RESOURCE_LOCK stage
    PASS_REGULAR_EXPRESSION "NEEDED[^\n]*\\[${DRACOSTEM_SONAME}\\]")
endif()

# The geometry helper's comparison harness (CGAL), when present.
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/comparators/CMakeLists.txt")
  add_subdirectory(comparators)
endif()

# The comparison harness (issue 9): Table 1 and the OpenMesh / CGAL / TetGen cross-checks.
add_subdirectory(harness)
