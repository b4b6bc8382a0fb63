//! What the command-line tests share: running the `armbench` binary, the modules that make
//! compile bombs, and comparing output folders.

pub mod compile_bombs;
pub mod out_files;

use std::process::Command;

/// Runs `armbench ARGS`: its exit code, standard output and standard error.
pub fn armbench(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_armbench")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
