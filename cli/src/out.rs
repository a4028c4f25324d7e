//! Where `mpc` writes: results on stdout, which end quietly when their reader is gone
//! (`mpc check SPEC | head`), errors on stderr, which never panic when stderr is closed, and
//! progress on stderr, on a terminal only.

use std::fmt;
use std::io::{self, IsTerminal, Write};
use std::time::{Duration, Instant};

/// `println!` for results: a line on stdout. When stdout is a closed pipe the process exits
/// quietly with success, as ripgrep does (`println!` would panic); any other write error is
/// reported and exits with code 1.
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

fn failed(e: &io::Error) -> ! {
    if e.kind() == io::ErrorKind::BrokenPipe {
        std::process::exit(0);
    }
    err_line(format_args!("error: cannot write to stdout: {e}"));
    std::process::exit(1);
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
