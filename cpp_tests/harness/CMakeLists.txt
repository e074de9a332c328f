# The comparison harness of issue 9: Table 1 of the paper reproduced (IDRA baselines by CGAL
# Mesh_3 and TetGen, Voronoi-Star, DRACO-Star, and the STEM rows once the library has STEM)
# and the cross-checks of the library's measures against OpenMesh, CGAL and TetGen. It uses
# the library only through its C API (DracoStem::dracostem, include/dracostem.h).
#
# Included by cpp_tests/CMakeLists.txt. Inputs:
#   DRACOSTEM_DATA            real images (default: $ENV{DRACOSTEM_DATA}, else
#                             <crate>/../shared/data). Missing images make the tests FAIL.
#   DRACOSTEM_CLI_EXECUTABLE  the dracostem CLI (top-level CMakeLists), for `synth`.
#   DRACOSTEM_REQUIRE_COMPARATORS  fail at configure time when CGAL, OpenMesh or TetGen is
#                             missing (scripts/test.sh sets it), instead of a warning.
#   DRACOSTEM_HARNESS_STEM    AUTO (default: STEM rows when include/dracostem.h declares
#                             dracostem_mesh_enhance), ON or OFF.
#
# Tests (label `harness`; ctest -L harness):
#   harness_synth                       the generated tissue (dracostem synth --preset hard)
#   table1_{generated,seg_2_ok,p194_t2} Table 1 rows of one image -> table1_NAME.{csv,md}
#   table1_report                       table1.{csv,md}, table1_readme.md, table1_spider_p194_t2.svg
#   crosscheck_openmesh_*               OpenMesh vs the library (checked method and baselines)
#   crosscheck_cgal_*                   CGAL vs the library
#   fem_tetgen_{generated,seg_2_ok,p194_t2}  the FEM-readiness claim, with the tetgen
#                                       executable
# Outputs go to <build>/cpp_tests/harness/table1/. `cmake --build . --target table1_readme`
# prints the README table again from the CSV files of the last run.

set(_missing "")
find_package(CGAL QUIET)
if(NOT CGAL_FOUND)
  list(APPEND _missing "CGAL (libcgal-dev)")
endif()
# CONFIG: CGAL puts its own (broken for Debian) FindOpenMesh.cmake on the module path.
find_package(OpenMesh CONFIG QUIET)
if(NOT TARGET OpenMeshCore)
  list(APPEND _missing "OpenMesh (libopenmesh-dev)")
endif()
find_program(DRACOSTEM_TETGEN_EXECUTABLE tetgen)
find_path(DRACOSTEM_TETGEN_INCLUDE_DIR tetgen.h)
find_library(DRACOSTEM_TETGEN_LIBRARY tet)
if(NOT DRACOSTEM_TETGEN_EXECUTABLE)
  list(APPEND _missing "the tetgen executable (tetgen)")
endif()
if(NOT DRACOSTEM_TETGEN_INCLUDE_DIR OR NOT DRACOSTEM_TETGEN_LIBRARY)
  list(APPEND _missing "libtet (libtet1.5-dev)")
endif()
if(_missing)
  list(JOIN _missing ", " _missing_text)
  if(DRACOSTEM_REQUIRE_COMPARATORS)
    message(FATAL_ERROR "comparison harness: missing ${_missing_text} and DRACOSTEM_REQUIRE_COMPARATORS is ON")
  endif()
  message(WARNING "comparison harness not built: missing ${_missing_text}")
  return()
endif()

# STEM rows: compiled in when the header declares dracostem_mesh_enhance.
set(DRACOSTEM_HARNESS_STEM AUTO CACHE STRING "Table 1 STEM rows: AUTO (when the header has dracostem_mesh_enhance), ON, OFF")
set_property(CACHE DRACOSTEM_HARNESS_STEM PROPERTY STRINGS AUTO ON OFF)
set(_header "${PROJECT_SOURCE_DIR}/include/dracostem.h")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_header}")
file(STRINGS "${_header}" _enhance_decl REGEX "dracostem_mesh_enhance[ \t]*\\(")
if(DRACOSTEM_HARNESS_STEM STREQUAL "AUTO")
  if(_enhance_decl)
    set(_have_stem 1)
  else()
    set(_have_stem 0)
  endif()
elseif(DRACOSTEM_HARNESS_STEM)
  set(_have_stem 1)
else()
  set(_have_stem 0)
endif()
if(_have_stem)
  set(DRACOSTEM_HARNESS_CHECKED draco_stem)
else()
  set(DRACOSTEM_HARNESS_CHECKED draco_star)
endif()
message(STATUS "comparison harness: STEM rows ${_have_stem}; cross-checks on ${DRACOSTEM_HARNESS_CHECKED} meshes")

add_executable(harness
  main.cpp harness.cpp table.cpp report.cpp
  idra_cgal.cpp      # CGAL translation unit 1 (Mesh_3)
  check_cgal.cpp     # CGAL translation unit 2 (hulls, PMP volumes and self-intersections)
  idra_tetgen.cpp check_openmesh.cpp check_tetgen.cpp)
set_target_properties(harness PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
target_compile_options(harness PRIVATE -Wall -Wextra -Werror)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  target_compile_options(harness PRIVATE -O2)  # CGAL Mesh_3 is ~14x slower unoptimised
endif()
target_compile_definitions(harness PRIVATE DRACOSTEM_HARNESS_HAVE_STEM=${_have_stem})
# Comparator headers are SYSTEM includes: their warnings do not fail our -Werror build.
target_include_directories(harness SYSTEM PRIVATE "${DRACOSTEM_TETGEN_INCLUDE_DIR}")
target_link_libraries(harness PRIVATE DracoStem::dracostem CGAL::CGAL OpenMeshCore "${DRACOSTEM_TETGEN_LIBRARY}")
# OpenMesh's PropertyT::push_back appends a default-constructed (uninitialised) VectorT,
# which g++ 12 reports from the instantiation in our file despite the SYSTEM include.
set_source_files_properties(check_openmesh.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

if(NOT DEFINED DRACOSTEM_DATA)
  if(DEFINED ENV{DRACOSTEM_DATA})
    set(DRACOSTEM_DATA "$ENV{DRACOSTEM_DATA}")
  else()
    get_filename_component(DRACOSTEM_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
  endif()
endif()
set(_out "${CMAKE_CURRENT_BINARY_DIR}/table1")
file(MAKE_DIRECTORY "${_out}")

# The generated tissue: the library's own generator (hard preset: ~360 cells, anisotropic,
# warped, cut by the bottom of the image).
add_test(NAME harness_synth
  COMMAND "${DRACOSTEM_CLI_EXECUTABLE}" synth --preset hard --seed 7 -o "${_out}/generated.inr")
set_tests_properties(harness_synth PROPERTIES FIXTURES_SETUP harness_generated LABELS harness TIMEOUT 120)

# Table 1 on each image; every mesh is dumped for the cross-checks.
set(_images
  generated "${_out}/generated.inr"
  seg_2_ok "${DRACOSTEM_DATA}/vplants/mars_alt_test/seg_2_ok.inr.gz"
  p194_t2 "${DRACOSTEM_DATA}/vplants/tissue_data/p194-t2_imgSeg_SegExp_CellShapeCorr.inr.gz")
set(_csvs "")
set(_tables "")
list(LENGTH _images _n)
math(EXPR _last "${_n} - 1")
foreach(i RANGE 0 ${_last} 2)
  math(EXPR j "${i} + 1")
  list(GET _images ${i} _name)
  list(GET _images ${j} _image)
  add_test(NAME table1_${_name} COMMAND harness table "${_image}" ${_name} "${_out}" --dump)
  set_tests_properties(table1_${_name} PROPERTIES FIXTURES_SETUP table1_${_name} LABELS harness TIMEOUT 900)
  list(APPEND _csvs "${_out}/table1_${_name}.csv")
  list(APPEND _tables table1_${_name})
endforeach()
set_tests_properties(table1_generated PROPERTIES FIXTURES_REQUIRED harness_generated)
add_test(NAME table1_report COMMAND harness report "${_out}" p194_t2 ${_csvs})
set_tests_properties(table1_report PROPERTIES FIXTURES_REQUIRED "${_tables}" LABELS harness TIMEOUT 120)
add_custom_target(table1_readme
  COMMAND harness report "${_out}" p194_t2 ${_csvs}
  COMMENT "Table 1 for the README from ${_out}/table1_*.csv (run ctest -L harness first)"
  VERBATIM)

# Cross-checks: NAME, the image's table fixture, the dump key, extra arguments.
function(dracostem_crosscheck check name image key)
  add_test(NAME crosscheck_${check}_${name}
    COMMAND harness ${check} "${_out}/${image}.${key}.dsm" ${ARGN})
  set_tests_properties(crosscheck_${check}_${name} PROPERTIES FIXTURES_REQUIRED table1_${image}
    LABELS harness TIMEOUT 600)
endfunction()
# The FEM-readiness check, on the checked meshes (DRACO-STEM): seg_2_ok, the generated
# tissue and p194-t2 (STEM leaves none of the crossing pairs of its DRACO mesh).
function(dracostem_fem image key)
  add_test(NAME fem_tetgen_${image}
    COMMAND harness fem "${_out}/${image}.${key}.dsm" "${_out}/${image}_fem"
            "${DRACOSTEM_TETGEN_EXECUTABLE}")
  set_tests_properties(fem_tetgen_${image} PROPERTIES FIXTURES_REQUIRED table1_${image}
    LABELS harness TIMEOUT 900)
endfunction()
foreach(_image seg_2_ok generated p194_t2)
  dracostem_fem(${_image} ${DRACOSTEM_HARNESS_CHECKED})
endforeach()
foreach(_image generated seg_2_ok)
  # The library's mesh (DRACO-STEM once STEM lands): every cell must be a closed 2-manifold.
  dracostem_crosscheck(openmesh ${_image} ${_image} ${DRACOSTEM_HARNESS_CHECKED} --expect-manifold)
  dracostem_crosscheck(cgal ${_image} ${_image} ${DRACOSTEM_HARNESS_CHECKED})
endforeach()
# The baselines of the generated tissue: pinched cells, so the agreement of the closure
# verdicts is tested both ways; interfaces of a tetrahedral mesh never cross.
foreach(_key idra_cgal idra_tetgen)
  dracostem_crosscheck(openmesh generated_${_key} generated ${_key})
  dracostem_crosscheck(cgal generated_${_key} generated ${_key})
endforeach()
# p194-t2's DRACO-Star mesh, whose walls cross (89 pairs, which STEM removes): every
# crossing pair the library reports must intersect for CGAL too.
dracostem_crosscheck(cgal p194_t2 p194_t2 draco_star)
