//! Chunk files `chunks/chunk-NNNNNNNN.bin`: one finished chunk, the unit
//! of resume and sharding. Written atomically, so after a crash (kill -9
//! included) a chunk file is either complete or absent.
//!
//! Layout (little-endian): `TAUTCHK1`, study hash (64 ASCII hex bytes), chunk
//! index `u64`, field count `u64`, then per field `len u64` + values in the
//! study dtype; reduction count `u64`, then per reduction `len u64` + records
//! (`cell, points, numeric, feasible: u64; sum, min, max: f64`); `END!`.

use crate::engine::{Agg, ChunkResult};
use crate::study::Dtype;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"TAUTCHK1";
const END: &[u8; 4] = b"END!";

pub fn path(dir: &Path, index: u64) -> PathBuf {
    dir.join("chunks").join(format!("chunk-{index:08}.bin"))
}

/// The field values of a chunk, in the dtype they were stored in.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredChunk {
    pub index: u64,
    /// Raw little-endian bytes per field.
    pub fields: Vec<Vec<u8>>,
    pub reductions: Vec<Vec<Agg>>,
}

pub fn encode(hash: &str, dtype: Dtype, r: &ChunkResult) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    let mut h = hash.as_bytes().to_vec();
    h.resize(64, b' ');
    out.extend_from_slice(&h[..64]);
    out.extend_from_slice(&r.index.to_le_bytes());
    out.extend_from_slice(&(r.fields.len() as u64).to_le_bytes());
    for f in &r.fields {
        out.extend_from_slice(&(f.len() as u64).to_le_bytes());
        match dtype {
            Dtype::F32 => f
                .iter()
                .for_each(|v| out.extend_from_slice(&(*v as f32).to_le_bytes())),
            Dtype::F64 => f
                .iter()
                .for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
        }
    }
    out.extend_from_slice(&(r.reductions.len() as u64).to_le_bytes());
    for red in &r.reductions {
        out.extend_from_slice(&(red.len() as u64).to_le_bytes());
        for a in red {
            for v in [a.cell, a.points, a.numeric, a.feasible] {
                out.extend_from_slice(&v.to_le_bytes());
            }
            for v in [a.sum, a.min, a.max] {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    out.extend_from_slice(END);
    out
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let s = self
            .b
            .get(self.at..self.at + n)
            .ok_or("truncated chunk file")?;
        self.at += n;
        Ok(s)
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
}

/// Decodes a chunk file, checking it belongs to the study with `hash`.
pub fn decode(bytes: &[u8], hash: &str, dtype: Dtype) -> Result<StoredChunk, String> {
    let mut r = Reader { b: bytes, at: 0 };
    if r.take(8)? != MAGIC {
        return Err("not a taut chunk file".into());
    }
    let h = String::from_utf8_lossy(r.take(64)?).trim_end().to_string();
    if h != hash {
        return Err("chunk file belongs to another study (hash differs)".into());
    }
    let index = r.u64()?;
    let nf = r.u64()? as usize;
    let mut fields = Vec::with_capacity(nf);
    for _ in 0..nf {
        let len = r.u64()? as usize;
        fields.push(r.take(len * dtype.size())?.to_vec());
    }
    let nr = r.u64()? as usize;
    let mut reductions = Vec::with_capacity(nr);
    for _ in 0..nr {
        let len = r.u64()? as usize;
        let mut v = Vec::with_capacity(len);
        for _ in 0..len {
            let (cell, points, numeric, feasible) = (r.u64()?, r.u64()?, r.u64()?, r.u64()?);
            let (sum, min, max) = (r.f64()?, r.f64()?, r.f64()?);
            v.push(Agg {
                cell,
                points,
                numeric,
                feasible,
                sum,
                min,
                max,
            });
        }
        reductions.push(v);
    }
    if r.take(4)? != END || r.at != bytes.len() {
        return Err("chunk file has a bad ending".into());
    }
    Ok(StoredChunk {
        index,
        fields,
        reductions,
    })
}

/// Reads and decodes a chunk file.
pub fn load(path: &Path, hash: &str, dtype: Dtype) -> Result<StoredChunk, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    decode(&bytes, hash, dtype).map_err(|e| format!("{}: {e}", path.display()))
}
