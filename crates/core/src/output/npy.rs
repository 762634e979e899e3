//! NumPy `.npy` version 1.0 files (little-endian, C order), as `numpy.load` reads them.

pub use super::NpyError;
use crate::study::Dtype;

/// The `.npy` header for an array of `dtype` and `shape`.
pub fn header(dtype: Dtype, shape: &[usize]) -> Vec<u8> {
    let descr = match dtype {
        Dtype::F32 => "<f4",
        Dtype::F64 => "<f8",
    };
    let shape_s = match shape.len() {
        0 => "()".to_string(),
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_s}, }}");
    // magic (6) + version (2) + header length (2) + dict + '\n', padded to 64 bytes.
    let unpadded = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat(unpadded.div_ceil(64) * 64 - unpadded));
    dict.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// A whole `.npy` file: header and data (already little-endian bytes).
pub fn file_bytes(dtype: Dtype, shape: &[usize], data: &[u8]) -> Vec<u8> {
    let mut out = header(dtype, shape);
    out.extend_from_slice(data);
    out
}

/// Reads a `.npy` file written by [`file_bytes`] back as f64 values with its
/// shape (for `taut verify`, plots and tests).
pub fn read(bytes: &[u8]) -> Result<(Vec<usize>, Vec<f64>), NpyError> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(NpyError::NotNpy);
    }
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let head = std::str::from_utf8(bytes.get(10..10 + hlen).ok_or(NpyError::TruncatedHeader)?)
        .map_err(|_| NpyError::HeaderNotText)?;
    let size = if head.contains("'<f4'") {
        4
    } else if head.contains("'<f8'") {
        8
    } else {
        return Err(NpyError::UnsupportedDtype(head.to_string()));
    };
    let shape_s = head
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .ok_or(NpyError::NoShape)?;
    let shape: Vec<usize> = shape_s
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse()
                .map_err(|_| NpyError::BadShape(shape_s.to_string()))
        })
        .collect::<Result<_, _>>()?;
    let data = &bytes[10 + hlen..];
    let count: usize = shape.iter().product();
    if data.len() != count * size {
        return Err(NpyError::WrongSize {
            got: data.len(),
            shape,
            need: count * size,
        });
    }
    let values = if size == 4 {
        data.chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64)
            .collect()
    } else {
        data.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    Ok((shape, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_aligned_and_round_trips() {
        let h = header(Dtype::F32, &[481, 321]);
        assert_eq!(h.len() % 64, 0);
        let data: Vec<u8> = (0..481 * 321)
            .flat_map(|i| (i as f32).to_le_bytes())
            .collect();
        let (shape, v) = read(&file_bytes(Dtype::F32, &[481, 321], &data)).unwrap();
        assert_eq!(shape, vec![481, 321]);
        assert_eq!(v[1000], 1000.0);
        let (shape, _) = read(&file_bytes(Dtype::F64, &[7], &[0u8; 56])).unwrap();
        assert_eq!(shape, vec![7]);
    }
}
