//! STEM: mesh enhancement of the DRACO mesh under forces (image attachment and others).

pub mod image_target;
