# Cross-check of dracostem's 3D Delaunay tetrahedrization against CGAL
# (issue 3 §7: same tetrahedra as CGAL::Delaunay_triangulation_3 on generic random points
# and on the barycenters of a real image).
#
# Included by the top-level CMakeLists with add_subdirectory(cpp_tests/comparators).
# Input variables:
#   DRACOSTEM_DELAUNAY_XYZ  (required) path of the built `delaunay_xyz` example binary
#                           (cargo build --release --example delaunay_xyz
#                            -> target/release/examples/delaunay_xyz).
#   DRACOSTEM_CLI           (optional) path of the `dracostem` CLI; when defined, the
#                           barycenters of the real images in DRACOSTEM_DATA are extracted
#                           with `dracostem info --barycenters FILE` and compared too.
#   DRACOSTEM_DATA          (optional) directory of the real images (default
#                           ${PROJECT_SOURCE_DIR}/../shared/data).
# Requires CGAL (Debian: libcgal-dev); when it is missing the comparison is not configured
# and a warning says so.

find_package(CGAL QUIET)
if(NOT CGAL_FOUND)
  message(WARNING "CGAL not found: the Delaunay cross-check against CGAL is not built")
  return()
endif()
if(NOT DEFINED DRACOSTEM_DELAUNAY_XYZ)
  message(FATAL_ERROR "cpp_tests/comparators: set DRACOSTEM_DELAUNAY_XYZ to the delaunay_xyz example binary")
endif()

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

# dracostem_delaunay_comparison(NAME GENERATE ARGS... | XYZ FILE): generate NAME.xyz with
# `delaunay_xyz GENERATE_ARGS... NAME.xyz` (or take an existing file with XYZ), then run
# both triangulators and compare their sorted tetrahedra byte for byte.
function(dracostem_delaunay_comparison name)
  cmake_parse_arguments(ARG "" "XYZ" "GENERATE" ${ARGN})
  if(ARG_XYZ)
    set(xyz "${ARG_XYZ}")
  else()
    set(xyz "${_cmp_dir}/${name}.xyz")
  endif()
  add_test(NAME delaunay_vs_cgal_${name}
    COMMAND ${CMAKE_COMMAND}
      "-DDELAUNAY_XYZ=${DRACOSTEM_DELAUNAY_XYZ}"
      "-DCGAL_DELAUNAY=$<TARGET_FILE:cgal_delaunay>"
      "-DGENERATE=${ARG_GENERATE}"
      "-DXYZ=${xyz}"
      "-DOUT=${_cmp_dir}/${name}"
      -P "${_cmp_script}")
endfunction()

dracostem_delaunay_comparison(random_1000_s1 GENERATE random 1000 1)
dracostem_delaunay_comparison(random_1000_s2 GENERATE random 1000 2)
dracostem_delaunay_comparison(random_20000_s3 GENERATE random 20000 3)
dracostem_delaunay_comparison(jittered_grid_12 GENERATE grid 12 4 0.2)
# Exact lattice: massively co-spherical, decided by the symbolic perturbation only
# (both use the lexicographic perturbation of CGAL's Delaunay_triangulation_3).
dracostem_delaunay_comparison(lattice_6 GENERATE grid 6 0 0)

if(DEFINED DRACOSTEM_CLI)
  if(NOT DEFINED DRACOSTEM_DATA)
    set(DRACOSTEM_DATA "${PROJECT_SOURCE_DIR}/../shared/data")
  endif()
  file(GLOB _images "${DRACOSTEM_DATA}/*.inr.gz" "${DRACOSTEM_DATA}/*.inr" "${DRACOSTEM_DATA}/*.tif")
  if(NOT _images)
    message(FATAL_ERROR "DRACOSTEM_CLI is set but no image found in ${DRACOSTEM_DATA}")
  endif()
  foreach(image IN LISTS _images)
    get_filename_component(_stem "${image}" NAME_WE)
    add_test(NAME delaunay_vs_cgal_barycenters_${_stem}
      COMMAND ${CMAKE_COMMAND}
        "-DDELAUNAY_XYZ=${DRACOSTEM_DELAUNAY_XYZ}"
        "-DCGAL_DELAUNAY=$<TARGET_FILE:cgal_delaunay>"
        "-DCLI=${DRACOSTEM_CLI}"
        "-DIMAGE=${image}"
        "-DXYZ=${_cmp_dir}/barycenters_${_stem}.xyz"
        "-DOUT=${_cmp_dir}/barycenters_${_stem}"
        -P "${_cmp_script}")
  endforeach()
endif()
