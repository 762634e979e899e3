//! `DIR/journal.bin`: which chunks are finished, each with a checksum of the
//! bytes it wrote, and its reduction partials.
//!
//! The field files are written in place ([`super::fields`]); the journal is
//! what makes a chunk count as done. A chunk is done when the journal holds a
//! valid record for it **and** the CRC-32 of its bytes in every field file
//! still equals the record's. `--resume` recomputes every other chunk,
//! `taut merge` and `taut verify` refuse them, so a flipped or lost byte never
//! enters a result.
//!
//! Layout (little-endian): a header `TAUTJNL1` + the study hash (64 ASCII
//! bytes, space padded), then records, in the order chunks finished:
//!
//! ```text
//! "CHNK"  payload length u32  payload  CRC-32(payload) u32
//! payload = chunk index u64
//!           field count u32, per field: CRC-32 of its bytes u32, NaN count u64
//!           reduction count u32, per reduction: record count u64, records
//!             (cell, points, numeric, feasible: u64; sum, min, max: f64)
//! ```
//!
//! A record that does not decode (torn by a kill, or corrupted) is skipped:
//! the reader looks for the next `CHNK` whose payload CRC holds, so one bad
//! record costs one chunk, never the records after it.

pub use super::JournalError;
use crate::engine::Agg;

const MAGIC: &[u8; 8] = b"TAUTJNL1";
const REC: &[u8; 4] = b"CHNK";
/// Header length: magic and study hash.
pub const HEADER_LEN: usize = 8 + 64;
/// Bytes of one reduction partial in a record.
const AGG_BYTES: usize = 7 * 8;

/// The checksum of one chunk's bytes in one field file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldSum {
    pub crc: u32,
    /// Values that are NaN (infeasible points): summed into the manifest.
    pub nan: u64,
}

/// One finished chunk.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub index: u64,
    /// One per plan field, in plan order.
    pub fields: Vec<FieldSum>,
    /// One list per plan reduction, in visit order (see [`crate::engine::ChunkResult`]).
    pub reductions: Vec<Vec<Agg>>,
}

/// The journal header of the study with `hash`.
pub fn header(hash: &str) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    let mut h = hash.as_bytes().to_vec();
    h.resize(64, b' ');
    out.extend_from_slice(&h[..64]);
    out
}

/// One record as appended to the journal.
pub fn encode(r: &Record) -> Vec<u8> {
    let mut p = Vec::with_capacity(
        8 + 4
            + 12 * r.fields.len()
            + 4
            + r.reductions
                .iter()
                .map(|v| 8 + AGG_BYTES * v.len())
                .sum::<usize>(),
    );
    p.extend_from_slice(&r.index.to_le_bytes());
    p.extend_from_slice(&(r.fields.len() as u32).to_le_bytes());
    for f in &r.fields {
        p.extend_from_slice(&f.crc.to_le_bytes());
        p.extend_from_slice(&f.nan.to_le_bytes());
    }
    p.extend_from_slice(&(r.reductions.len() as u32).to_le_bytes());
    for red in &r.reductions {
        p.extend_from_slice(&(red.len() as u64).to_le_bytes());
        for a in red {
            for v in [a.cell, a.points, a.numeric, a.feasible] {
                p.extend_from_slice(&v.to_le_bytes());
            }
            for v in [a.sum, a.min, a.max] {
                p.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    let mut out = Vec::with_capacity(p.len() + 12);
    out.extend_from_slice(REC);
    out.extend_from_slice(&(p.len() as u32).to_le_bytes());
    out.extend_from_slice(&p);
    out.extend_from_slice(&crc32fast::hash(&p).to_le_bytes());
    out
}

/// A bounds-checked little-endian reader: every read of corrupted input is
/// an error, never a panic or an allocation larger than the input.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.at.checked_add(n)?;
        let s = self.b.get(self.at..end)?;
        self.at = end;
        Some(s)
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn f64(&mut self) -> Option<f64> {
        Some(f64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn remaining(&self) -> usize {
        self.b.len() - self.at
    }
}

fn decode_payload(p: &[u8]) -> Option<Record> {
    let mut r = Reader { b: p, at: 0 };
    let index = r.u64()?;
    let nf = r.u32()? as usize;
    if nf.checked_mul(12)? > r.remaining() {
        return None;
    }
    let mut fields = Vec::with_capacity(nf);
    for _ in 0..nf {
        fields.push(FieldSum {
            crc: r.u32()?,
            nan: r.u64()?,
        });
    }
    let nr = r.u32()? as usize;
    if nr.checked_mul(8)? > r.remaining() {
        return None;
    }
    let mut reductions = Vec::with_capacity(nr);
    for _ in 0..nr {
        let len = usize::try_from(r.u64()?).ok()?;
        if len.checked_mul(AGG_BYTES)? > r.remaining() {
            return None;
        }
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
    (r.remaining() == 0).then_some(Record {
        index,
        fields,
        reductions,
    })
}

/// The record starting at `at`, and where the next one starts.
fn record_at(b: &[u8], at: usize) -> Option<(Record, usize)> {
    let mut r = Reader { b, at };
    if r.take(4)? != REC {
        return None;
    }
    let len = r.u32()? as usize;
    let payload = r.take(len)?;
    let crc = r.u32()?;
    if crc32fast::hash(payload) != crc {
        return None;
    }
    Some((decode_payload(payload)?, r.at))
}

/// What reading a journal found.
#[derive(Debug, Default)]
pub struct Contents {
    pub records: Vec<Record>,
    /// Byte ranges that held no valid record (torn or corrupted).
    pub damaged: Vec<(usize, usize)>,
}

/// Decodes a whole journal of the study with `hash`. A journal of another
/// study is an error; damaged records are skipped and reported.
pub fn decode(bytes: &[u8], hash: &str) -> Result<Contents, JournalError> {
    if bytes.len() < HEADER_LEN || bytes[..HEADER_LEN] != header(hash)[..] {
        return Err(if bytes.starts_with(MAGIC) {
            JournalError::OtherStudy
        } else {
            JournalError::BadHeader
        });
    }
    let mut out = Contents::default();
    let mut at = HEADER_LEN;
    while at < bytes.len() {
        if let Some((rec, next)) = record_at(bytes, at) {
            out.records.push(rec);
            at = next;
            continue;
        }
        // Skip to the next position where a valid record starts.
        let from = at;
        at += 1;
        while at < bytes.len() {
            if bytes[at..].starts_with(REC) && record_at(bytes, at).is_some() {
                break;
            }
            at += 1;
        }
        out.damaged.push((from, at));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(index: u64) -> Record {
        Record {
            index,
            fields: vec![
                FieldSum { crc: 7, nan: 3 },
                FieldSum {
                    crc: 0xdead_beef,
                    nan: 0,
                },
            ],
            reductions: vec![
                vec![Agg {
                    cell: 4,
                    points: 10,
                    numeric: 9,
                    feasible: 2,
                    sum: 1.5,
                    min: 0.25,
                    max: f64::INFINITY,
                }],
                vec![],
            ],
        }
    }

    fn journal(n: u64) -> Vec<u8> {
        let mut b = header("abc");
        for i in 0..n {
            b.extend(encode(&sample(i)));
        }
        b
    }

    #[test]
    fn records_round_trip() {
        let c = decode(&journal(5), "abc").unwrap();
        assert!(c.damaged.is_empty());
        assert_eq!(c.records, (0..5).map(sample).collect::<Vec<_>>());
        assert!(decode(&journal(1), "abd")
            .unwrap_err()
            .to_string()
            .contains("another study"));
    }

    #[test]
    fn one_corrupted_record_costs_only_that_record() {
        let b = journal(5);
        let rec_len = encode(&sample(0)).len();
        // Every byte of record 2, flipped one at a time.
        for off in 0..rec_len {
            let mut c = b.clone();
            c[HEADER_LEN + 2 * rec_len + off] ^= 0x40;
            let got = decode(&c, "abc").unwrap();
            let idx: Vec<u64> = got.records.iter().map(|r| r.index).collect();
            assert_eq!(idx, [0, 1, 3, 4], "flip at byte {off}");
            assert_eq!(got.damaged.len(), 1);
        }
        // A torn tail: every truncation keeps exactly the whole records.
        for cut in HEADER_LEN..b.len() {
            let got = decode(&b[..cut], "abc").unwrap();
            assert_eq!(got.records.len(), (cut - HEADER_LEN) / rec_len);
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic() {
        // Random garbage after a valid header, and records whose counts are
        // huge (the old chunk format panicked with "capacity overflow").
        let mut rnd = crate::util::test_rng(11);
        for len in [0usize, 3, 17, 200, 3000] {
            let mut b = header("abc");
            b.extend((0..len).map(|_| ((rnd() + 1.0) * 128.0) as u8));
            let _ = decode(&b, "abc");
        }
        let mut p = Vec::new();
        p.extend_from_slice(&0u64.to_le_bytes());
        p.extend_from_slice(&u32::MAX.to_le_bytes());
        let mut b = header("abc");
        b.extend_from_slice(REC);
        b.extend_from_slice(&(p.len() as u32).to_le_bytes());
        b.extend_from_slice(&p);
        b.extend_from_slice(&crc32fast::hash(&p).to_le_bytes());
        let got = decode(&b, "abc").unwrap();
        assert!(got.records.is_empty());
        assert_eq!(got.damaged.len(), 1);
    }
}
