//! End-to-end runs of the `mirage` binary, one test binary for every suite (each binary links
//! the whole workspace, so one saves minutes of linking).
#![allow(clippy::unwrap_used)]

mod basics;
mod common;
mod determinism;
#[cfg(feature = "edit")]
mod edit_smoke;
mod exits;
mod mutations;
mod physical;
mod plate;
mod sequence;
mod silent;
