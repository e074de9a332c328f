//! The quality estimators of the paper (§2.3.4) and two more, the voxelization of closed
//! cell surfaces, and the report (table, JSON, SVG spider plot).
