//! `pusher`: `train`'s command line with this crate's task, expert and learner registered.

fn main() -> std::process::ExitCode {
    pusher::register();
    train::cli_main()
}
