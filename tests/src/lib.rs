//! Cross-crate tests of antcov (in `tests/`): the determinism contract, bundled worlds, the
//! shape of the source (function length, no module circle).

// Shipped code reports bad input as an error, never a panic; unit tests may unwrap.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]
