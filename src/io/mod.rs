//! Mesh files: PLY (cell complex) writer and reader, VTU, Gmsh MSH 4.1 and OBJ writers.
