//! Cross-crate tests, one module per area; each module's own overview says what it covers.

mod determinism;
mod shape;
mod worlds;
