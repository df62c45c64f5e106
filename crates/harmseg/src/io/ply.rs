//! PLY through the `ply-rs-bw` crate (`ply_rs_bw`): the reader (ASCII, binary little- and
//! big-endian, with its property setters for vertices and faces) and the binary little-endian
//! writer, with or without per-face colours ([`write_ply_with_face_colors`]).

use std::io::Cursor;
use std::path::Path;

use ply_rs_bw::parser::{Parser as PlyParser, Reader as PlyReader};
use ply_rs_bw::ply::{
    Addable, BeginList, ElementDef, Encoding, Header, PropertyAccess, PropertyAccessResult,
    PropertyDef, PropertyType, ScalarType,
};
use ply_rs_bw::writer::Writer as PlyWriter;

use super::atomic::write_atomic;
use super::arrays::MeshArrays;
use crate::error::{HarmsegError, Result};

/// Writes a binary little-endian PLY with per-face colours: vertices `double x, y, z`, faces
/// `list uchar int vertex_indices` followed by `uchar red, green, blue` (`colors[i]` is the
/// colour of face `i`). The extension of `path` is not checked. The file is replaced atomically.
///
/// # Errors
/// [`HarmsegError::InvalidParameter`] when `colors.len() != faces.len()`,
/// [`HarmsegError::InvalidMesh`] for a vertex index that does not fit the 32-bit `int` of the
/// format, [`HarmsegError::Io`] when writing fails.
pub fn write_ply_with_face_colors(
    path: &Path,
    vertices: &[[f64; 3]],
    faces: &[[usize; 3]],
    colors: &[[u8; 3]],
) -> Result<()> {
    if colors.len() != faces.len() {
        return Err(HarmsegError::InvalidParameter(format!(
            "writing '{}': {} face colors given for {} faces",
            path.display(),
            colors.len(),
            faces.len()
        )));
    }
    write_ply_impl(path, vertices, faces, Some(colors))
}

/// A PLY vertex as read: only `x`, `y`, `z` are kept, of any scalar type.
#[derive(Default)]
struct PlyVertexIn {
    p: [f64; 3],
}

impl PlyVertexIn {
    fn set(&mut self, name: &str, value: f64) -> PropertyAccessResult {
        let axis = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return PropertyAccessResult::Ignored,
        };
        self.p[axis] = value;
        PropertyAccessResult::Set
    }
}

impl PropertyAccess for PlyVertexIn {
    fn new() -> Self {
        Self::default()
    }
    fn set_char(&mut self, name: &str, value: i8) -> PropertyAccessResult {
        self.set(name, f64::from(value))
    }
    fn set_uchar(&mut self, name: &str, value: u8) -> PropertyAccessResult {
        self.set(name, f64::from(value))
    }
    fn set_short(&mut self, name: &str, value: i16) -> PropertyAccessResult {
        self.set(name, f64::from(value))
    }
    fn set_ushort(&mut self, name: &str, value: u16) -> PropertyAccessResult {
        self.set(name, f64::from(value))
    }
    fn set_int(&mut self, name: &str, value: i32) -> PropertyAccessResult {
        self.set(name, f64::from(value))
    }
    fn set_uint(&mut self, name: &str, value: u32) -> PropertyAccessResult {
        self.set(name, f64::from(value))
    }
    fn set_float(&mut self, name: &str, value: f32) -> PropertyAccessResult {
        self.set(name, f64::from(value))
    }
    fn set_double(&mut self, name: &str, value: f64) -> PropertyAccessResult {
        self.set(name, value)
    }
}

fn is_index_list(name: &str) -> bool {
    name == "vertex_indices" || name == "vertex_index"
}

/// A PLY face as read: the vertex index list (any integer type); a negative index is kept
/// aside for the error message.
#[derive(Default)]
struct PlyFaceIn {
    indices: Vec<u32>,
    negative: Option<i64>,
}

impl PlyFaceIn {
    fn set_signed<T: Copy + Into<i64>>(
        &mut self,
        name: &str,
        values: &[T],
    ) -> PropertyAccessResult {
        if !is_index_list(name) {
            return PropertyAccessResult::Ignored;
        }
        self.indices.clear();
        for &v in values {
            let v: i64 = v.into();
            match u32::try_from(v) {
                Ok(u) => self.indices.push(u),
                Err(_) => {
                    self.negative.get_or_insert(v);
                    self.indices.push(0);
                }
            }
        }
        PropertyAccessResult::Set
    }
    fn set_unsigned<T: Copy + Into<u32>>(
        &mut self,
        name: &str,
        values: &[T],
    ) -> PropertyAccessResult {
        if !is_index_list(name) {
            return PropertyAccessResult::Ignored;
        }
        self.indices.clear();
        self.indices.extend(values.iter().map(|&v| v.into()));
        PropertyAccessResult::Set
    }
}

impl PropertyAccess for PlyFaceIn {
    fn new() -> Self {
        Self::default()
    }
    fn begin_list_uint(&mut self, name: &str, _len: usize) -> BeginList<'_, u32> {
        if is_index_list(name) {
            BeginList::Fill(&mut self.indices)
        } else {
            BeginList::UseSetter
        }
    }
    fn begin_list_float(&mut self, name: &str, _len: usize) -> BeginList<'_, f32> {
        if is_index_list(name) {
            BeginList::UnsupportedType
        } else {
            BeginList::UseSetter
        }
    }
    fn begin_list_double(&mut self, name: &str, _len: usize) -> BeginList<'_, f64> {
        if is_index_list(name) {
            BeginList::UnsupportedType
        } else {
            BeginList::UseSetter
        }
    }
    fn set_list_char(&mut self, name: &str, value: Vec<i8>) -> PropertyAccessResult {
        self.set_signed(name, &value)
    }
    fn set_list_uchar(&mut self, name: &str, value: Vec<u8>) -> PropertyAccessResult {
        self.set_unsigned(name, &value)
    }
    fn set_list_short(&mut self, name: &str, value: Vec<i16>) -> PropertyAccessResult {
        self.set_signed(name, &value)
    }
    fn set_list_ushort(&mut self, name: &str, value: Vec<u16>) -> PropertyAccessResult {
        self.set_unsigned(name, &value)
    }
    fn set_list_int(&mut self, name: &str, value: Vec<i32>) -> PropertyAccessResult {
        self.set_signed(name, &value)
    }
    fn set_list_uint(&mut self, name: &str, value: Vec<u32>) -> PropertyAccessResult {
        self.set_unsigned(name, &value)
    }
}

/// An element of no interest: read (to move past it) and dropped.
struct PlySkip;

impl PropertyAccess for PlySkip {
    fn new() -> Self {
        PlySkip
    }
}

fn is_integer(t: &ScalarType) -> bool {
    !matches!(t, ScalarType::Float | ScalarType::Double)
}

/// Checks the header has what [`parse_ply`] needs.
fn check_ply_header(path: &Path, header: &Header) -> Result<()> {
    let vertex = header
        .elements
        .get("vertex")
        .ok_or_else(|| HarmsegError::parse(path, "the PLY header declares no 'vertex' element"))?;
    for axis in ["x", "y", "z"] {
        match vertex.properties.get(axis).map(|p| &p.data_type) {
            Some(PropertyType::Scalar(_)) => {}
            Some(PropertyType::List(..)) => {
                return Err(HarmsegError::parse(
                    path,
                    format!("the PLY vertex property '{axis}' is a list, expected a number"),
                ))
            }
            None => {
                return Err(HarmsegError::parse(
                    path,
                    format!("the PLY 'vertex' element has no property '{axis}'"),
                ))
            }
        }
    }
    let face = header.elements.get("face").ok_or_else(|| {
        HarmsegError::parse(
            path,
            format!(
                "the PLY header declares no 'face' element: {} vertices and no faces (a point cloud?); \
                 harmseg segments triangle surfaces",
                vertex.count
            ),
        )
    })?;
    let list = face
        .properties
        .iter()
        .find(|(name, _)| is_index_list(name))
        .map(|(_, p)| &p.data_type);
    match list {
        Some(PropertyType::List(_, item)) if is_integer(item) => Ok(()),
        Some(_) => Err(HarmsegError::parse(
            path,
            "the PLY face property 'vertex_indices' must be a list of integers",
        )),
        None => Err(HarmsegError::parse(
            path,
            "the PLY 'face' element has no list property 'vertex_indices' or 'vertex_index'",
        )),
    }
}

pub(super) fn parse_ply(path: &Path, bytes: &[u8]) -> Result<MeshArrays> {
    // ply_rs_bw's messages span several lines (with tabs): make them one line.
    let ply_err = |e: ply_rs_bw::parser::ParseError| {
        let message = e
            .to_string()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        HarmsegError::parse(path, message)
    };
    let mut reader = PlyReader::new(Cursor::new(bytes));
    let header = PlyParser::<PlySkip>::new()
        .read_header(&mut reader)
        .map_err(ply_err)?;
    check_ply_header(path, &header)?;

    let mut vertices: Option<Vec<[f64; 3]>> = None;
    let mut face_lists: Option<Vec<PlyFaceIn>> = None;
    for (name, element) in &header.elements {
        if vertices.is_some() && face_lists.is_some() {
            break; // the rest of the file is of no interest
        }
        match name.as_str() {
            "vertex" => {
                let read = PlyParser::<PlyVertexIn>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(ply_err)?;
                vertices = Some(read.into_iter().map(|v| v.p).collect());
            }
            "face" => {
                let read = PlyParser::<PlyFaceIn>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(ply_err)?;
                face_lists = Some(read);
            }
            _ => {
                PlyParser::<PlySkip>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(ply_err)?;
            }
        }
    }
    // `check_ply_header` made sure both elements exist, so both were read.
    let vertices = vertices.unwrap_or_default();
    let face_lists = face_lists.unwrap_or_default();

    let mut faces = Vec::with_capacity(face_lists.len());
    for (f, face) in face_lists.iter().enumerate() {
        if let Some(v) = face.negative {
            return Err(HarmsegError::parse(
                path,
                format!("face {f}: negative vertex index {v}"),
            ));
        }
        let idx = &face.indices;
        if idx.len() < 3 {
            return Err(HarmsegError::parse(
                path,
                format!("face {f} has {} vertices, at least 3 are needed", idx.len()),
            ));
        }
        for k in 2..idx.len() {
            faces.push([idx[0] as usize, idx[k - 1] as usize, idx[k] as usize]);
        }
    }
    Ok((vertices, faces))
}

/// A vertex as written: `double x, y, z`.
struct PlyVertexOut([f64; 3]);

impl PropertyAccess for PlyVertexOut {
    fn new() -> Self {
        PlyVertexOut([0.0; 3])
    }
    fn get_double(&self, name: &str) -> Option<f64> {
        match name {
            "x" => Some(self.0[0]),
            "y" => Some(self.0[1]),
            "z" => Some(self.0[2]),
            _ => None,
        }
    }
}

/// A face as written: `list uchar int vertex_indices` and, optionally, `uchar red, green, blue`.
struct PlyFaceOut {
    indices: [i32; 3],
    rgb: [u8; 3],
}

impl PropertyAccess for PlyFaceOut {
    fn new() -> Self {
        PlyFaceOut {
            indices: [0; 3],
            rgb: [0; 3],
        }
    }
    fn get_list_int(&self, name: &str) -> Option<&[i32]> {
        (name == "vertex_indices").then_some(&self.indices[..])
    }
    fn get_uchar(&self, name: &str) -> Option<u8> {
        match name {
            "red" => Some(self.rgb[0]),
            "green" => Some(self.rgb[1]),
            "blue" => Some(self.rgb[2]),
            _ => None,
        }
    }
}

pub(super) fn write_ply_impl(
    path: &Path,
    vertices: &[[f64; 3]],
    faces: &[[usize; 3]],
    colors: Option<&[[u8; 3]]>,
) -> Result<()> {
    // The format stores indices as 32-bit signed ints: check before touching the file system.
    let mut faces_i32 = Vec::with_capacity(faces.len());
    for (f, face) in faces.iter().enumerate() {
        let mut out = [0i32; 3];
        for (slot, &v) in out.iter_mut().zip(face) {
            *slot = i32::try_from(v).map_err(|_| {
                HarmsegError::InvalidMesh(format!(
                    "writing '{}': face {f} has vertex index {v}, too large for a PLY int",
                    path.display()
                ))
            })?;
        }
        faces_i32.push(out);
    }

    let mut header = Header::new();
    header.encoding = Encoding::BinaryLittleEndian;
    let mut vertex_def = ElementDef::new("vertex".to_string());
    vertex_def.count = vertices.len();
    for axis in ["x", "y", "z"] {
        vertex_def.properties.add(PropertyDef::new(
            axis.to_string(),
            PropertyType::Scalar(ScalarType::Double),
        ));
    }
    let mut face_def = ElementDef::new("face".to_string());
    face_def.count = faces.len();
    face_def.properties.add(PropertyDef::new(
        "vertex_indices".to_string(),
        PropertyType::List(ScalarType::UChar, ScalarType::Int),
    ));
    if colors.is_some() {
        for channel in ["red", "green", "blue"] {
            face_def.properties.add(PropertyDef::new(
                channel.to_string(),
                PropertyType::Scalar(ScalarType::UChar),
            ));
        }
    }
    header.elements.add(vertex_def.clone());
    header.elements.add(face_def.clone());

    write_atomic(path, |w| {
        let mut w = w;
        PlyWriter::<PlySkip>::new().write_header(&mut w, &header)?;
        let vertex_writer = PlyWriter::<PlyVertexOut>::new();
        for v in vertices {
            vertex_writer.write_little_endian_element(&mut w, &PlyVertexOut(*v), &vertex_def)?;
        }
        let face_writer = PlyWriter::<PlyFaceOut>::new();
        for (f, indices) in faces_i32.iter().enumerate() {
            let rgb = colors.and_then(|c| c.get(f).copied()).unwrap_or([0; 3]);
            let face = PlyFaceOut {
                indices: *indices,
                rgb,
            };
            face_writer.write_little_endian_element(&mut w, &face, &face_def)?;
        }
        Ok(())
    })
}
