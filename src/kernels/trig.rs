//! Batched sine/cosine and arc tangent through the crate's own polynomials.
