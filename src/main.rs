//! The `boresight` binary: see `boresight --help`.

fn main() -> std::process::ExitCode {
    boresight::cli::main()
}
