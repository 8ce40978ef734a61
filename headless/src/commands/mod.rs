//! The commands of `wec`, one file each.

pub mod compare;
pub mod demo;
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
