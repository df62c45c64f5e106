//! Face-label `.seg` files (one non-negative integer per line, line `i` the label of face `i`),
//! read and written with the standard library only.

use std::fs;
use std::path::Path;

use super::atomic::write_atomic;
use super::arrays::text_of;
use crate::error::{HarmsegError, Result};

/// Reads a face-label `.seg` file: one non-negative integer per line, line `i` (counting from
/// 0) is the label of face `i`. Surrounding whitespace and `\r\n` line ends are accepted, and so
/// are blank lines at the end of the file; a blank line between labels is an error.
///
/// # Errors
/// [`HarmsegError::Io`] when the file cannot be read, [`HarmsegError::Parse`] naming the
/// (1-based) line of the first entry that is not a non-negative integer.
pub fn read_seg(path: &Path) -> Result<Vec<usize>> {
    let bytes = fs::read(path).map_err(|e| HarmsegError::io(path, e))?;
    let text = text_of(&bytes);
    let mut labels = Vec::with_capacity(text.len() / 2 + 1);
    let mut first_blank: Option<usize> = None;
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let entry = line.trim();
        if entry.is_empty() {
            first_blank.get_or_insert(line_no);
            continue;
        }
        if let Some(blank) = first_blank {
            return Err(HarmsegError::parse(
                path,
                format!("line {blank}: empty line (expected one label per face)"),
            ));
        }
        let label = entry.parse::<usize>().map_err(|_| {
            HarmsegError::parse(
                path,
                format!("line {line_no}: expected a non-negative integer label, found '{entry}'"),
            )
        })?;
        labels.push(label);
    }
    Ok(labels)
}

/// Writes a face-label `.seg` file: one label per line, in face order, each line ending with a
/// newline (an empty slice gives an empty file). The file is replaced atomically.
///
/// # Errors
/// [`HarmsegError::Io`] when writing fails.
pub fn write_seg(path: &Path, labels: &[usize]) -> Result<()> {
    write_atomic(path, |w| {
        for label in labels {
            writeln!(w, "{label}")?;
        }
        Ok(())
    })
}
