//! The `wec` command line: argument parsing, the commands, and the one place where errors
//! become exit codes (0 ok, 2 bad input, 1 anything else).

pub mod cli;
pub mod error;
pub mod hydro_cmd;
pub mod run_cmd;
