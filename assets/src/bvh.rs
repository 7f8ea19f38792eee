//! BVH motion capture: parser.
