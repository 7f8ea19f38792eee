//! Axis-angle and rotation vectors: the Rodrigues matrix and its inverse.
