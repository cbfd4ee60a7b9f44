//! penumbra-study: what the `penumbra` command and the Python package (crates/penumbra-py)
//! share, so that the same request gives the same scene, the same frame and the same facts in
//! both: a scene made renderable from a request ([`setup`]), and the tables `penumbra
//! techniques --json` and `penumbra scene info --json` print ([`catalog`]), and a comparison
//! of techniques against the reference ([`compare`]).
//!
//! Errors are `anyhow` errors whose text is the CLI's, flags included (`--light SPEC: ...`),
//! since both front ends show it to a user as is.

pub mod catalog;
pub mod compare;
pub mod setup;

pub use setup::{AoRequest, LookRequest, Prepare, load, look_request, prepare};
