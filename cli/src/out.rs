//! Where `mpc` writes: results on stdout, errors on stderr, which never panic when stderr is
//! closed, and progress on stderr, on a terminal only.
//!
//! # A closed stdout
//! A command whose result is its standard output (`check`, `fk`, `bench`, `completions`) loses
//! that result when stdout is closed (`mpc check SPEC | true`): it stops with a line on stderr
//! and exit code [`BROKEN_PIPE`] (141, what a shell reports for a program killed by SIGPIPE,
//! so `set -o pipefail` sees it as it sees `cat`'s). A command that wrote its result to a file
//! first (`solve -o`, `generate -o`, `simulate --out`) calls [`delivered`] once the file is in
//! place: its stdout is a report from then on, and a closed stdout no longer ends it (the exit
//! code is the command's own). The file is always written before anything is printed about it.

use std::fmt;
use std::io::{self, IsTerminal, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The exit code of a command whose standard output was closed before its result was written:
/// 128 + SIGPIPE (13).
pub(crate) const BROKEN_PIPE: u8 = 141;

/// Set by [`delivered`]: the command's result is in a file, stdout is a report.
static DELIVERED: AtomicBool = AtomicBool::new(false);

/// The command's result is written (to the file the user named): a closed stdout loses nothing
/// from now on.
pub(crate) fn delivered() {
    DELIVERED.store(true, Ordering::Relaxed);
}

/// `println!` for results: a line on stdout. A closed pipe ends the command (see the module
/// docs) unless its result was [`delivered`]; any other write error is reported and exits with
/// code 1.
macro_rules! outln {
    () => {
        $crate::out::line(format_args!(""))
    };
    ($($t:tt)*) => {
        $crate::out::line(format_args!($($t)*))
    };
}
pub(crate) use outln;

/// `eprintln!` for errors: a line on stderr, and nothing (no panic) when stderr is closed or
/// full; the exit code says what happened.
macro_rules! errln {
    ($($t:tt)*) => {
        $crate::out::err_line(format_args!($($t)*))
    };
}
pub(crate) use errln;

/// Writes `args` and a newline to stderr, ignoring errors (see [`errln!`]).
pub(crate) fn err_line(args: fmt::Arguments<'_>) {
    let mut err = io::stderr().lock();
    let _ = err.write_fmt(args).and_then(|()| err.write_all(b"\n"));
}

/// Writes `args` and a newline to stdout (see [`outln!`]).
pub(crate) fn line(args: fmt::Arguments<'_>) {
    let mut out = io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.write_all(b"\n")) {
        failed(&e);
    }
}

/// Writes `bytes` to stdout and flushes it (see [`outln!`]).
pub(crate) fn bytes(bytes: &[u8]) {
    let mut out = io::stdout().lock();
    if let Err(e) = out.write_all(bytes).and_then(|()| out.flush()) {
        failed(&e);
    }
}

fn failed(e: &io::Error) {
    if e.kind() == io::ErrorKind::BrokenPipe {
        if DELIVERED.load(Ordering::Relaxed) {
            return;
        }
        err_line(format_args!(
            "error: standard output was closed (broken pipe) before the result was written: it is lost"
        ));
        crate::publish::exit(i32::from(BROKEN_PIPE));
    }
    err_line(format_args!("error: cannot write to stdout: {e}"));
    crate::publish::exit(1);
}

/// A progress line on stderr, `label done/total steps`, redrawn in place (`\r`) at most ten
/// times a second and erased when dropped. Drawn only when stderr is a terminal: piped or
/// redirected, nothing is written, and stdout never sees any of it.
pub(crate) struct Progress {
    label: String,
    total: usize,
    on: bool,
    last: Option<Instant>,
    /// Characters on the line now.
    drawn: usize,
}

impl Progress {
    /// The progress of `total` steps of `label`.
    pub(crate) fn new(label: impl Into<String>, total: usize) -> Self {
        Self { label: label.into(), total, on: io::stderr().is_terminal(), last: None, drawn: 0 }
    }

    /// A line that only says what is under way (`label ...`), until dropped.
    pub(crate) fn note(label: impl Into<String>) -> Self {
        let mut p = Self::new(label, 0);
        p.draw(format!("{} ...", p.label));
        p
    }

    /// `done` of the total steps are done.
    pub(crate) fn set(&mut self, done: usize) {
        if !self.on {
            return;
        }
        let now = Instant::now();
        let due = self.last.is_none_or(|t| now.duration_since(t) >= Duration::from_millis(100));
        if due || done >= self.total {
            self.last = Some(now);
            self.draw(format!("{} {done}/{} steps", self.label, self.total));
        }
    }

    fn draw(&mut self, text: String) {
        if !self.on {
            return;
        }
        let n = text.chars().count();
        let pad = self.drawn.saturating_sub(n);
        let _ = write!(io::stderr(), "\r{text}{:pad$}", "");
        self.drawn = n;
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if self.on && self.drawn > 0 {
            let _ = write!(io::stderr(), "\r{:w$}\r", "", w = self.drawn);
        }
    }
}

/// Why a command that prints its own errors stopped: a usage error (exit code 2) or any other
/// error (exit code 1); the text is the whole message.
pub(crate) enum Failure {
    Usage(String),
    Error(String),
}

/// The exit code of a command's `result`, its error printed to stderr.
pub(crate) fn exit_code(result: Result<(), Failure>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(Failure::Usage(e)) => {
            errln!("{e}");
            std::process::ExitCode::from(2)
        }
        Err(Failure::Error(e)) => {
            errln!("{e}");
            std::process::ExitCode::FAILURE
        }
    }
}
