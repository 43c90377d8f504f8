//! The `train` binary: [`train::cli_main`].

fn main() -> std::process::ExitCode {
    train::cli_main()
}
