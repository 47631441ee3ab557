//! # dimdem (host)
//!
//! The std side of dimdem: scene files, packings, the stage driver, outputs, the paper's
//! dimensionless calculator and scaling assessment. Physics lives in `dimdem-core`; this crate
//! parses, orchestrates and writes.
#![forbid(unsafe_code)]
#![allow(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

pub mod advise;
pub mod bench;
pub mod cell;
pub mod checkpoint;
pub mod console;
pub mod drive;
pub mod error;
pub mod held;
pub mod output;
pub mod packing;
pub mod resolve;
pub mod run;
pub mod scale;
pub mod scene;
pub mod shim;
pub mod sweep;
pub mod units;
pub mod view;
