# One Delaunay comparison (run with cmake -P by the tests of CMakeLists.txt):
# 1. the points: `DELAUNAY_XYZ GENERATE... XYZ` when GENERATE is set, or
#    `CLI info --barycenters XYZ IMAGE` when IMAGE is set, else the existing file XYZ;
# 2. `DELAUNAY_XYZ tetra XYZ OUT.rust.tets` and `CGAL_DELAUNAY XYZ OUT.cgal.tets`;
# 3. the two files must be identical and non-empty.

function(run_checked)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()

if(GENERATE)
  run_checked("${DELAUNAY_XYZ}" ${GENERATE} "${XYZ}")
elseif(IMAGE)
  run_checked("${CLI}" info --barycenters "${XYZ}" "${IMAGE}")
endif()
if(NOT EXISTS "${XYZ}")
  message(FATAL_ERROR "no point file ${XYZ}")
endif()

run_checked("${DELAUNAY_XYZ}" tetra "${XYZ}" "${OUT}.rust.tets")
run_checked("${CGAL_DELAUNAY}" "${XYZ}" "${OUT}.cgal.tets")

file(SIZE "${OUT}.cgal.tets" cgal_size)
if(cgal_size EQUAL 0)
  message(FATAL_ERROR "CGAL produced no tetrahedron for ${XYZ}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files "${OUT}.rust.tets" "${OUT}.cgal.tets"
  RESULT_VARIABLE differ)
if(NOT differ EQUAL 0)
  file(STRINGS "${OUT}.rust.tets" rust_lines)
  file(STRINGS "${OUT}.cgal.tets" cgal_lines)
  list(LENGTH rust_lines nr)
  list(LENGTH cgal_lines nc)
  message(FATAL_ERROR "tetrahedra differ for ${XYZ}: ${nr} (dracostem) vs ${nc} (CGAL); "
    "see ${OUT}.rust.tets and ${OUT}.cgal.tets")
endif()
file(STRINGS "${OUT}.rust.tets" rust_lines)
list(LENGTH rust_lines nr)
message(STATUS "identical: ${nr} tetrahedra")
