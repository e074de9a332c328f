//! DRACO: carving of the Delaunay complex, adjacency-complex optimization (energy and
//! simulated annealing), layer aggregation, dualization and interface triangulation.
