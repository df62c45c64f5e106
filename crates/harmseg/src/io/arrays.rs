//! What every reader shares: the arrays a mesh reader returns, and a file's bytes as text.

/// Vertices and triangles, the result of every mesh reader.
pub(super) type MeshArrays = (Vec<[f64; 3]>, Vec<[usize; 3]>);

/// The file as text: invalid UTF-8 (only possible in comments or names that matter to no
/// parser here) is replaced, a leading byte order mark is dropped.
pub(super) fn text_of(bytes: &[u8]) -> std::borrow::Cow<'_, str> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    String::from_utf8_lossy(bytes)
}
