//! Batched rotation of vectors by quaternions, and its inverse.
