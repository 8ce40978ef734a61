//! The `wec` command line: argument parsing, the commands, and the one place where errors
//! become exit codes (0 ok, 2 bad input, 1 anything else).

pub mod cli;
pub mod compare_cmd;
pub mod error;
pub mod hydro_cmd;
pub mod inspect_cmd;
pub mod interrupt;
pub mod meshes;
pub mod plots;
pub mod progress;
pub mod record;
pub mod render;
pub mod render_cmd;
pub mod run_cmd;
pub mod validate_cmd;
