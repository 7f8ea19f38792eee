//! Batched orthonormalisation of nearly-rotation 3×3 matrices.
