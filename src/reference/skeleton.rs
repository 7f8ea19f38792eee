//! Joint hierarchies: validated parent arrays, local to model, skinning palettes.
