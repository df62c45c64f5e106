//! OFF (ASCII, 3D: `OFF` and its `ST`/`C`/`N` variants) with a small parser of its own, no
//! crate: the reader (polygons fan-triangulated) and the writer.

use std::io::{self, Write};
use std::path::Path;

use super::arrays::MeshArrays;
use crate::error::{HarmsegError, Result};

/// A token for an error message, shortened if long.
fn shown(token: &str) -> String {
    if token.chars().count() > 40 {
        let short: String = token.chars().take(40).collect();
        format!("{short}...")
    } else {
        token.to_string()
    }
}

/// The lines of a text file that hold data: `#` comments cut off, blank lines skipped, each with
/// its 1-based line number.
struct DataLines<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
}

impl<'a> DataLines<'a> {
    fn new(text: &'a str) -> Self {
        DataLines {
            lines: text.lines().enumerate(),
        }
    }
}

impl<'a> Iterator for DataLines<'a> {
    type Item = (usize, &'a str);
    fn next(&mut self) -> Option<Self::Item> {
        for (i, line) in self.lines.by_ref() {
            let data = match line.find('#') {
                Some(p) => &line[..p],
                None => line,
            };
            if !data.trim_ascii().is_empty() {
                return Some((i + 1, data));
            }
        }
        None
    }
}

/// `OFF` and its variants with optional per-vertex data (`ST`, `C`, `N` prefixes, in any
/// combination); the extra vertex columns are ignored.
fn is_off_keyword(token: &str) -> bool {
    match token.strip_suffix("OFF") {
        Some(prefix) => prefix.chars().all(|c| matches!(c, 'S' | 'T' | 'C' | 'N')),
        None => false,
    }
}

pub(super) fn parse_off(path: &Path, text: &str) -> Result<MeshArrays> {
    let err = |line: usize, msg: String| HarmsegError::parse(path, format!("line {line}: {msg}"));
    let eof = |msg: String| HarmsegError::parse(path, format!("unexpected end of file: {msg}"));
    let mut lines = DataLines::new(text);

    // Header, possibly followed by the counts on the same line.
    let (header_line, header) = lines
        .next()
        .ok_or_else(|| eof("expected the 'OFF' header".to_string()))?;
    let mut tokens = header.split_ascii_whitespace();
    let keyword = tokens.next().unwrap_or("");
    if !is_off_keyword(keyword) {
        if keyword.len() > 3 && keyword.ends_with("OFF") {
            return Err(HarmsegError::UnsupportedFormat {
                path: path.to_path_buf(),
                message: format!(
                    "OFF variant '{}' is not supported (only 3D OFF)",
                    shown(keyword)
                ),
            });
        }
        return Err(err(
            header_line,
            format!("expected the 'OFF' header, found '{}'", shown(keyword)),
        ));
    }
    let rest: Vec<&str> = tokens.collect();
    if rest.first() == Some(&"BINARY") {
        return Err(HarmsegError::UnsupportedFormat {
            path: path.to_path_buf(),
            message: "binary OFF is not supported".to_string(),
        });
    }
    let (count_line, counts) = if rest.is_empty() {
        let (l, c) = lines
            .next()
            .ok_or_else(|| eof("expected the counts line 'nVertices nFaces nEdges'".to_string()))?;
        (l, c.split_ascii_whitespace().collect::<Vec<_>>())
    } else {
        (header_line, rest)
    };
    let count = |k: usize, what: &str| -> Result<usize> {
        let tok = counts.get(k).ok_or_else(|| {
            err(
                count_line,
                format!("expected 'nVertices nFaces nEdges', the {what} count is missing"),
            )
        })?;
        tok.parse::<usize>()
            .map_err(|_| err(count_line, format!("invalid {what} count '{}'", shown(tok))))
    };
    let nv = count(0, "vertex")?;
    let nf = count(1, "face")?;

    // Never trust the counts for allocation: a line takes at least 6 bytes ("0 0 0\n").
    let mut vertices: Vec<[f64; 3]> = Vec::with_capacity(nv.min(text.len() / 6 + 1));
    for i in 0..nv {
        let (line_no, line) = lines
            .next()
            .ok_or_else(|| eof(format!("expected {nv} vertices, found {i}")))?;
        let mut tokens = line.split_ascii_whitespace();
        let mut p = [0.0f64; 3];
        for (axis, slot) in p.iter_mut().enumerate() {
            let tok = tokens.next().ok_or_else(|| {
                err(
                    line_no,
                    format!("vertex {i}: expected 3 coordinates, found {axis}"),
                )
            })?;
            *slot = tok.parse::<f64>().map_err(|_| {
                err(
                    line_no,
                    format!("vertex {i}: invalid coordinate '{}'", shown(tok)),
                )
            })?;
        }
        vertices.push(p);
    }

    let mut faces: Vec<[usize; 3]> = Vec::with_capacity(nf.min(text.len() / 8 + 1));
    for f in 0..nf {
        let (line_no, line) = lines
            .next()
            .ok_or_else(|| eof(format!("expected {nf} faces, found {f}")))?;
        let mut tokens = line.split_ascii_whitespace();
        let k_tok = tokens.next().unwrap_or("");
        let k: usize = k_tok.parse().map_err(|_| {
            err(
                line_no,
                format!("face {f}: invalid vertex count '{}'", shown(k_tok)),
            )
        })?;
        if k < 3 {
            return Err(err(
                line_no,
                format!("face {f} has {k} vertices, at least 3 are needed"),
            ));
        }
        let mut index = |j: usize| -> Result<usize> {
            let tok = tokens.next().ok_or_else(|| {
                err(
                    line_no,
                    format!("face {f}: expected {k} vertex indices, found {j}"),
                )
            })?;
            let v: i64 = tok.parse().map_err(|_| {
                err(
                    line_no,
                    format!("face {f}: invalid vertex index '{}'", shown(tok)),
                )
            })?;
            usize::try_from(v)
                .map_err(|_| err(line_no, format!("face {f}: negative vertex index {v}")))
        };
        let first = index(0)?;
        let mut prev = index(1)?;
        for j in 2..k {
            let next = index(j)?;
            faces.push([first, prev, next]);
            prev = next;
        }
    }
    Ok((vertices, faces))
}

pub(super) fn write_off_to(w: &mut dyn Write, vertices: &[[f64; 3]], faces: &[[usize; 3]]) -> io::Result<()> {
    writeln!(w, "OFF")?;
    writeln!(w, "{} {} 0", vertices.len(), faces.len())?;
    for [x, y, z] in vertices {
        writeln!(w, "{x} {y} {z}")?;
    }
    for [a, b, c] in faces {
        writeln!(w, "3 {a} {b} {c}")?;
    }
    Ok(())
}
