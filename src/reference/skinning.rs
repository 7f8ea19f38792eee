//! Skinning: linear blend and dual-quaternion skinning of points and normals.
