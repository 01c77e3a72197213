//! Crease patterns: lattice, material, creases with M/V, mesh settings, and the TOML file format.
