//! Reading an accessor's elements out of its buffer view, every byte range checked first.
//!
//! The glTF spec's layout (glTF 2.0, "Accessors"): element `i` starts at
//! `view.byteOffset + accessor.byteOffset + i * stride`, with the view's `byteStride` or, when
//! absent, the element's own size. The last element must end inside the view and the view
//! inside its buffer; a file that breaks this is an error naming the accessor and the bytes.
//! Normalised integers map to [0, 1] (unsigned, `c / max`) or [-1, 1] (signed,
//! `max(c / max, -1)`).

use std::path::Path;

use gltf::accessor::{DataType, Dimensions};

use crate::formats::error::FormatError;

/// An accessor's elements as f64, `components` per element, in element order.
pub struct Elements {
    pub values: Vec<f64>,
    pub components: usize,
    /// The component type was an integer type (joints and indices must be).
    pub integer: bool,
}

impl Elements {
    pub fn count(&self) -> usize {
        self.values.len() / self.components.max(1)
    }

    pub fn element(&self, i: usize) -> &[f64] {
        &self.values[i * self.components..(i + 1) * self.components]
    }
}

fn components_of(dimensions: Dimensions) -> usize {
    match dimensions {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        Dimensions::Mat2 => 4,
        Dimensions::Mat3 => 9,
        Dimensions::Mat4 => 16,
    }
}

fn component_bytes(data_type: DataType) -> usize {
    match data_type {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

fn decode(bytes: &[u8], data_type: DataType, normalized: bool) -> f64 {
    let raw = match data_type {
        DataType::I8 => bytes[0] as i8 as f64,
        DataType::U8 => bytes[0] as f64,
        DataType::I16 => i16::from_le_bytes([bytes[0], bytes[1]]) as f64,
        DataType::U16 => u16::from_le_bytes([bytes[0], bytes[1]]) as f64,
        DataType::U32 => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as f64,
        DataType::F32 => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as f64,
    };
    if !normalized {
        return raw;
    }
    match data_type {
        DataType::I8 => (raw / 127.0).max(-1.0),
        DataType::U8 => raw / 255.0,
        DataType::I16 => (raw / 32767.0).max(-1.0),
        DataType::U16 => raw / 65535.0,
        DataType::U32 => raw / u32::MAX as f64,
        DataType::F32 => raw,
    }
}

/// Reads `accessor` from `buffers`; `what` names it in errors ("POSITION of mesh `Body`").
pub fn read(
    accessor: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
    path: &Path,
    what: &str,
) -> Result<Elements, FormatError> {
    let index = accessor.index();
    let error = |message: String| {
        FormatError::whole_file(path, format!("accessor {index} ({what}): {message}"))
    };
    if accessor.sparse().is_some() {
        return Err(error(
            "sparse accessors are not supported; export the file without sparse storage".into(),
        ));
    }
    let components = components_of(accessor.dimensions());
    let data_type = accessor.data_type();
    let integer = data_type != DataType::F32;
    let count = accessor.count();
    let Some(view) = accessor.view() else {
        // No buffer view and not sparse: every element is zero (glTF 2.0, "Sparse Accessors").
        return Ok(Elements {
            values: vec![0.0; count * components],
            components,
            integer,
        });
    };
    if matches!(accessor.dimensions(), Dimensions::Mat2 | Dimensions::Mat3)
        && component_bytes(data_type) < 4
    {
        return Err(error(
            "byte and short MAT2/MAT3 accessors (column padding) are not supported".into(),
        ));
    }
    let size = component_bytes(data_type);
    let element = size * components;
    let stride = view.stride().unwrap_or(element);
    if stride < element {
        return Err(error(format!(
            "buffer view {} has a byteStride of {stride}, less than the element's {element} bytes",
            view.index()
        )));
    }
    let buffer_index = view.buffer().index();
    let buffer = buffers
        .get(buffer_index)
        .ok_or_else(|| error(format!("buffer {buffer_index} does not exist")))?;
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|end| end > buffer.len()) {
        return Err(error(format!(
            "buffer view {} (bytes {}..{}) lies outside buffer {buffer_index} ({} bytes)",
            view.index(),
            view.offset(),
            view.offset().saturating_add(view.length()),
            buffer.len()
        )));
    }
    let data = &buffer[view.offset()..view.offset() + view.length()];
    let needed = match count {
        0 => Some(0),
        n => (n - 1)
            .checked_mul(stride)
            .and_then(|b| b.checked_add(accessor.offset()))
            .and_then(|b| b.checked_add(element)),
    };
    let Some(needed) = needed.filter(|&n| n <= data.len()) else {
        return Err(error(format!(
            "{count} elements of {element} bytes from byte {} (stride {stride}) reach past the end of buffer view {}, which holds {} bytes",
            accessor.offset(),
            view.index(),
            data.len()
        )));
    };
    debug_assert!(needed <= data.len());
    let mut values = Vec::with_capacity(count * components);
    let normalized = accessor.normalized();
    for i in 0..count {
        let start = accessor.offset() + i * stride;
        for c in 0..components {
            let at = start + c * size;
            values.push(decode(&data[at..at + size], data_type, normalized));
        }
    }
    Ok(Elements {
        values,
        components,
        integer,
    })
}
