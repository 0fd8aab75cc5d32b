//! The `gonio` command: the desktop app by default, and headless sub-commands (see README).

fn main() -> std::process::ExitCode {
    gonio::cli::main()
}
