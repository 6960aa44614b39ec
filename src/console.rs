//! Printing that never panics: [`outln!`](crate::outln), [`out!`](crate::out)
//! and [`errln!`](crate::errln) write to standard output and error, a closed
//! pipe (`… | head`) ends the program quietly with status 141 (128 + SIGPIPE,
//! as a shell shows for `yes | head`), and [`error_text`] puts an error and
//! its causes on one line. Used by the commands ([`crate::commands`]) and the
//! argument parser ([`crate::cli`]), which both depend on it and not on each
//! other's helpers.

use std::io::Write;

/// Exit status when standard output is a closed pipe: 128 + SIGPIPE.
pub const BROKEN_PIPE_EXIT: u8 = 141;

/// Write to standard output and flush. A closed pipe ends the program
/// quietly with [`BROKEN_PIPE_EXIT`]; any other failure (a full disk) is
/// reported on standard error and ends it with status 1, so that nothing
/// is lost silently.
pub fn write_stdout(args: std::fmt::Arguments<'_>) {
    let mut stdout = std::io::stdout().lock();
    if let Err(error) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        if error.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(i32::from(BROKEN_PIPE_EXIT));
        }
        write_stderr(format_args!(
            "error: cannot write to standard output: {error}\n"
        ));
        std::process::exit(1);
    }
}

/// Write to standard error; a failure is ignored (there is nowhere left to
/// report it).
pub fn write_stderr(args: std::fmt::Arguments<'_>) {
    let mut stderr = std::io::stderr().lock();
    let _ = stderr.write_fmt(args).and_then(|()| stderr.flush());
}

/// An error and its causes on one line, `a: b: c`, leaving out a cause
/// whose text the message before it already includes (most of our errors
/// print their cause themselves).
pub fn error_text(error: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in error.chain() {
        let part = cause.to_string();
        if text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

/// `print!` that ends the program quietly on a closed pipe (see
/// [`write_stdout`]).
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => { $crate::console::write_stdout(format_args!($($arg)*)) };
}

/// `println!` that ends the program quietly on a closed pipe (see
/// [`write_stdout`]).
#[macro_export]
macro_rules! outln {
    () => { $crate::console::write_stdout(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::console::write_stdout(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `eprintln!` that never panics (see [`write_stderr`]).
#[macro_export]
macro_rules! errln {
    () => { $crate::console::write_stderr(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::console::write_stderr(format_args!("{}\n", format_args!($($arg)*))) };
}
