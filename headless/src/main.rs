//! `wec`: the command-line front end of wec-twin.

fn main() -> std::process::ExitCode {
    wec::cli::main()
}
