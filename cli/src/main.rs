//! `mpc`: the command with the reference problems compiled in (see the library, `mpc_cli`).

fn main() -> std::process::ExitCode {
    mpc_cli::main_with(Vec::new())
}
