//! The commands of `wec`, one file each.

pub mod compare;
pub mod demo;
pub mod follow;
pub mod hydro;
pub mod inspect;
pub mod meshes;
pub mod optimize;
pub mod plot;
pub mod regress;
pub mod render;
pub mod run;
pub mod sweep;
pub mod validate;

/// `--model` values: the names of [`twin::ModelKind`] (here, below the argument parser of
/// `cli.rs` that dispatches to the commands, so that the commands' own arguments take it
/// without importing the parser).
pub fn model_kind(value: &str) -> Result<twin::ModelKind, String> {
    value.parse()
}
