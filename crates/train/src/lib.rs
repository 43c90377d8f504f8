//! The user's entry point: configs, CLI, run directories and logging (filled by the train issue).
