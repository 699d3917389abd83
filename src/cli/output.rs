//! Standard output and error that behave in pipes: a reader that goes away (`| head -1`) is not an
//! error to report nor a reason to panic. Writes to standard output return the I/O error, which
//! [`is_closed_pipe`] recognises and `main` turns into the conventional quiet exit; notes and
//! progress on standard error are dropped when it is gone.

use std::io::Write as _;

/// Writes one line to standard output (the `println!` of the command line, without its panic).
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::cli::output::line(format_args!($($t)*))
    };
}
pub(crate) use outln;

/// One line to standard output.
pub fn line(args: std::fmt::Arguments) -> std::io::Result<()> {
    let mut o = std::io::stdout().lock();
    o.write_fmt(args)?;
    o.write_all(b"\n")
}

/// Text to standard output, as it is.
pub fn text(s: &str) -> std::io::Result<()> {
    std::io::stdout().lock().write_all(s.as_bytes())
}

/// One line to standard error; nothing if it is closed.
pub fn note(args: std::fmt::Arguments) {
    let mut e = std::io::stderr().lock();
    let _ = e.write_fmt(args).and_then(|_| e.write_all(b"\n"));
}

/// What the command line adds to a library error it reports: the flag that does what the error says
/// was not asked for.
pub fn hint(e: &anyhow::Error) -> &'static str {
    use flexlink::fmu::package::PackageError;
    use flexlink::io::error::IoError;
    use flexlink::studies::error::StudyError;
    let exists = e.chain().any(|c| {
        matches!(c.downcast_ref::<IoError>(), Some(IoError::Exists { .. }))
            || matches!(c.downcast_ref::<StudyError>(), Some(StudyError::File(IoError::Exists { .. })))
            || matches!(c.downcast_ref::<PackageError>(), Some(PackageError::Io(IoError::Exists { .. })))
    });
    if exists {
        "; pass --force to overwrite it"
    } else {
        ""
    }
}

/// Whether an error is a closed standard output (the reader went away).
pub fn is_closed_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe))
}
