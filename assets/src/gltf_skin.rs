//! Skinned glTF 2.0 characters: loader.
