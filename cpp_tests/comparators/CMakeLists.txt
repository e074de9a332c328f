# Cross-check of dracostem's 3D Delaunay tetrahedrization against CGAL
# (issue 3 §7: same tetrahedra as CGAL::Delaunay_triangulation_3 on generic random points
# and on the barycenters of a real image).
#
# Included by the top-level CMakeLists (cpp_tests/CMakeLists.txt) with
# add_subdirectory(comparators); can also be configured standalone from a wrapper project.
# Input variables:
#   DRACOSTEM_DELAUNAY_XYZ  path of the built `delaunay_xyz` example binary. When it is not
#                           set, the example is built here with cargo
#                           (DRACOSTEM_CARGO_EXECUTABLE, DRACOSTEM_CARGO_TARGET_DIR, both set
#                           by the top-level CMakeLists), into
#                           <target-dir>/release/examples/delaunay_xyz.
#   DRACOSTEM_DATA          directory of the real images (default
#                           <crate root>/../shared/data). The barycenter comparisons on real
#                           images FAIL (they are not skipped) when the files are missing.
#   DRACOSTEM_COMPARE_CLI_BARYCENTERS (option, OFF) also compare on barycenters extracted
#                           by the CLI (`${DRACOSTEM_CLI} info --barycenters OUT.xyz IMAGE`),
#                           once the CLI has that command; DRACOSTEM_CLI is its path.
# Requires CGAL (Debian: libcgal-dev); when it is missing the comparison is not configured
# and a warning says so, or configuration fails with DRACOSTEM_REQUIRE_COMPARATORS=ON (as
# scripts/test.sh sets it, so that CI never skips the comparison).

find_package(CGAL QUIET)
if(NOT CGAL_FOUND)
  if(DRACOSTEM_REQUIRE_COMPARATORS)
    message(FATAL_ERROR "CGAL not found (Debian: libcgal-dev) and DRACOSTEM_REQUIRE_COMPARATORS is ON")
  endif()
  message(WARNING "CGAL not found: the Delaunay cross-check against CGAL is not built")
  return()
endif()

get_filename_component(_crate_root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
if(NOT DEFINED DRACOSTEM_DELAUNAY_XYZ)
  if(NOT DEFINED DRACOSTEM_CARGO_EXECUTABLE)
    find_program(DRACOSTEM_CARGO_EXECUTABLE cargo HINTS "$ENV{HOME}/.cargo/bin" REQUIRED)
  endif()
  if(NOT DEFINED DRACOSTEM_CARGO_TARGET_DIR)
    set(DRACOSTEM_CARGO_TARGET_DIR "${CMAKE_BINARY_DIR}/cargo")
  endif()
  set(DRACOSTEM_DELAUNAY_XYZ "${DRACOSTEM_CARGO_TARGET_DIR}/release/examples/delaunay_xyz")
  add_custom_target(dracostem_delaunay_xyz ALL
    COMMAND "${DRACOSTEM_CARGO_EXECUTABLE}" build --release --locked
            --target-dir "${DRACOSTEM_CARGO_TARGET_DIR}" --example delaunay_xyz
    WORKING_DIRECTORY "${_crate_root}"
    BYPRODUCTS "${DRACOSTEM_DELAUNAY_XYZ}"
    COMMENT "cargo build --release --example delaunay_xyz"
    USES_TERMINAL)
endif()
if(NOT DEFINED DRACOSTEM_DATA)
  set(DRACOSTEM_DATA "${_crate_root}/../shared/data")
endif()
option(DRACOSTEM_COMPARE_CLI_BARYCENTERS
  "Compare the Delaunay with CGAL on barycenters extracted by the dracostem CLI" OFF)

add_executable(cgal_delaunay cgal_delaunay.cpp)
target_compile_features(cgal_delaunay PRIVATE cxx_std_17)
# CGAL's headers come in as SYSTEM includes (via its imported target), so -Werror applies to
# our code only.
target_link_libraries(cgal_delaunay PRIVATE CGAL::CGAL)
target_compile_options(cgal_delaunay PRIVATE -Wall -Wextra -Werror)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # CGAL is very slow without optimisation.
  target_compile_options(cgal_delaunay PRIVATE -O2)
endif()

set(_cmp_dir "${CMAKE_CURRENT_BINARY_DIR}/delaunay_cmp")
file(MAKE_DIRECTORY "${_cmp_dir}")
set(_cmp_script "${CMAKE_CURRENT_SOURCE_DIR}/compare_delaunay.cmake")

# dracostem_delaunay_comparison(NAME GENERATE ARGS... | IMAGE FILE [CLI]): make NAME.xyz
# with `delaunay_xyz ARGS... NAME.xyz` (generated points), or the barycenters of the label
# image FILE (with `delaunay_xyz barycenters`, or with the CLI when CLI is given); then run
# both triangulators and compare their sorted tetrahedra byte for byte.
function(dracostem_delaunay_comparison name)
  cmake_parse_arguments(ARG "CLI" "IMAGE" "GENERATE" ${ARGN})
  set(cli "")
  if(ARG_CLI)
    set(cli "${DRACOSTEM_CLI}")
  endif()
  add_test(NAME delaunay_vs_cgal_${name}
    COMMAND ${CMAKE_COMMAND}
      "-DDELAUNAY_XYZ=${DRACOSTEM_DELAUNAY_XYZ}"
      "-DCGAL_DELAUNAY=$<TARGET_FILE:cgal_delaunay>"
      "-DGENERATE=${ARG_GENERATE}"
      "-DIMAGE=${ARG_IMAGE}"
      "-DCLI=${cli}"
      "-DXYZ=${_cmp_dir}/${name}.xyz"
      "-DOUT=${_cmp_dir}/${name}"
      -P "${_cmp_script}")
  set_tests_properties(delaunay_vs_cgal_${name} PROPERTIES LABELS comparators TIMEOUT 600)
endfunction()

dracostem_delaunay_comparison(random_1000_s1 GENERATE random 1000 1)
dracostem_delaunay_comparison(random_1000_s2 GENERATE random 1000 2)
dracostem_delaunay_comparison(random_20000_s3 GENERATE random 20000 3)
dracostem_delaunay_comparison(jittered_grid_12 GENERATE grid 12 4 0.2)
# Exact lattices: massively co-spherical, decided by the symbolic perturbation only
# (both use the lexicographic perturbation of CGAL's Delaunay_triangulation_3).
dracostem_delaunay_comparison(lattice_6 GENERATE grid 6 0 0)
dracostem_delaunay_comparison(lattice_10 GENERATE grid 10 0 0)
# A lattice moved by about one ulp: exact predicates needed, naive floating point fails.
dracostem_delaunay_comparison(ulp_lattice_8 GENERATE grid 8 5 1e-15)
# Points on a sphere (rounded to doubles: nearly co-spherical) and their centre.
dracostem_delaunay_comparison(sphere_2000 GENERATE sphere 2000 6)

# Barycenters of the cells of real images (issue 3 §7).
# name;path pairs under DRACOSTEM_DATA.
set(_real_images
  meta_display_stack vplants/tissue_meta_display_stack/segmentation.inr.gz
  seg_2_ok vplants/mars_alt_test/seg_2_ok.inr.gz
  p194_t1 vplants/tissue_data/p194-t1_imgSeg_SegExp_CellShapeCorr.inr.gz
  p194_t2 vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz)
list(LENGTH _real_images _n)
math(EXPR _last "${_n} - 1")
foreach(i RANGE 0 ${_last} 2)
  math(EXPR j "${i} + 1")
  list(GET _real_images ${i} _stem)
  list(GET _real_images ${j} _image)
  dracostem_delaunay_comparison(barycenters_${_stem} IMAGE "${DRACOSTEM_DATA}/${_image}")
  if(DRACOSTEM_COMPARE_CLI_BARYCENTERS)
    dracostem_delaunay_comparison(cli_barycenters_${_stem} IMAGE "${DRACOSTEM_DATA}/${_image}" CLI)
  endif()
endforeach()
