//! The `wec` command line: argument parsing, the commands, and the one place where errors
//! become exit codes (0 ok, 2 bad input, 1 anything else).

pub mod cli;
pub mod commands;
pub mod error;
pub mod fit_cache;
pub mod fuzz_entry;
pub mod interrupt;
pub mod live;
pub mod meshes;
pub mod outputs;
pub mod playback;
pub mod plots;
pub mod progress;
pub mod record;
pub mod regress;
pub mod render;
pub mod run_source;
pub mod shortest;
