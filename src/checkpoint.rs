//! Checkpoints: the complete state of a [`World`] as bytes, so that a run resumed from a
//! checkpoint continues **bit-identically** to an uninterrupted run.
//!
//! Everything that influences later steps is saved: the configuration, every per-grain array
//! (including the leap-frog half-step velocities, the time-centred estimates, the mobility of
//! fresh grains and the forces of the last evaluation), the generator state, the insertion
//! schedule and the pending grain, the outflow queue and counters, and both Verlet pair lists
//! with their reference positions (the list contents decide how the force sums are grouped,
//! hence the rounding). Scratch buffers are not saved.
//!
//! Format: `MAGPILE-CHECKPOINT\0`, format version (u32), payload length (u64), payload,
//! FNV-1a 64-bit checksum of the payload; all little-endian. A truncated or corrupt file is
//! refused with [`Error::InvalidArgument`] naming the problem; nothing is half-loaded.
//! Checkpoints are meant for the same magpile version on the same kind of machine; the format
//! version changes whenever the layout does.

use crate::error::{Error, Result};

const MAGIC: &[u8; 19] = b"MAGPILE-CHECKPOINT\0";
/// Version of the checkpoint layout.
pub const FORMAT_VERSION: u32 = 2;

/// FNV-1a, 64 bit, fed piece by piece (for data written in pieces, e.g. a run's series files,
/// whose checkpoint records the hash of what was written so far).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Feeds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// The hash of everything fed so far.
    pub fn value(&self) -> u64 {
        self.0
    }

    /// A hasher that continues from a hash `value` of earlier bytes (FNV-1a's state is its
    /// value), e.g. to append to a file whose hash a checkpoint recorded.
    pub fn from_value(value: u64) -> Fnv1a {
        Fnv1a(value)
    }
}

/// FNV-1a, 64 bit.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h = Fnv1a::default();
    h.update(bytes);
    h.value()
}

/// Little-endian byte writer (for callers that checkpoint more than a world, e.g. a run's
/// measurement records next to [`crate::World::checkpoint`]).
#[derive(Default)]
pub struct Writer {
    pub buf: Vec<u8>,
}

#[allow(missing_docs)]
impl Writer {
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    pub fn bool(&mut self, v: bool) {
        self.u8(v as u8);
    }
    pub fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.buf.extend_from_slice(s.as_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.f64(x);
        }
    }
    pub fn u64s(&mut self, v: &[u64]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.u64(x);
        }
    }
    pub fn u32s(&mut self, v: &[u32]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.u32(x);
        }
    }
}

/// Little-endian byte reader that fails cleanly (truncated/corrupt) at the end of the data.
pub struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

fn truncated(what: &str) -> Error {
    Error::InvalidArgument(format!(
        "checkpoint is truncated or corrupt (while reading {what})"
    ))
}

#[allow(missing_docs)]
impl<'a> Reader<'a> {
    pub fn new(data: &'a [u8]) -> Reader<'a> {
        Reader { data, at: 0 }
    }
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if self.data.len() - self.at < n {
            return Err(truncated(what));
        }
        let s = &self.data[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    pub fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.take(1, what)?[0])
    }
    pub fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    pub fn u64(&mut self, what: &str) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    pub fn f64(&mut self, what: &str) -> Result<f64> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    pub fn bool(&mut self, what: &str) -> Result<bool> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(truncated(what)),
        }
    }
    fn len(&mut self, what: &str, elem: usize) -> Result<usize> {
        let n = self.u64(what)?;
        if n > ((self.data.len() - self.at) / elem) as u64 {
            return Err(truncated(what));
        }
        Ok(n as usize)
    }
    pub fn str(&mut self, what: &str) -> Result<String> {
        let n = self.len(what, 1)?;
        String::from_utf8(self.take(n, what)?.to_vec()).map_err(|_| truncated(what))
    }
    pub fn f64s(&mut self, what: &str) -> Result<Vec<f64>> {
        let n = self.len(what, 8)?;
        (0..n).map(|_| self.f64(what)).collect()
    }
    pub fn u64s(&mut self, what: &str) -> Result<Vec<u64>> {
        let n = self.len(what, 8)?;
        (0..n).map(|_| self.u64(what)).collect()
    }
    pub fn u32s(&mut self, what: &str) -> Result<Vec<u32>> {
        let n = self.len(what, 4)?;
        (0..n).map(|_| self.u32(what)).collect()
    }
    /// Whether every byte was read.
    pub fn finished(&self) -> bool {
        self.at == self.data.len()
    }
}

/// Wraps a payload in the checkpoint envelope.
pub fn seal(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(payload.len() + 40);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    out.extend_from_slice(&fnv1a(payload).to_le_bytes());
    out
}

/// Checks the envelope and returns the payload.
pub fn open(bytes: &[u8]) -> Result<&[u8]> {
    let header = MAGIC.len() + 4 + 8;
    if bytes.len() < header || &bytes[..MAGIC.len()] != MAGIC {
        return Err(Error::InvalidArgument(
            "not a magpile checkpoint (bad magic bytes)".into(),
        ));
    }
    let version = u32::from_le_bytes(bytes[MAGIC.len()..MAGIC.len() + 4].try_into().unwrap());
    if version != FORMAT_VERSION {
        return Err(Error::InvalidArgument(format!(
            "checkpoint format version {version}, this magpile reads version {FORMAT_VERSION}"
        )));
    }
    let len = u64::from_le_bytes(bytes[MAGIC.len() + 4..header].try_into().unwrap());
    if (bytes.len() - header) as u64 != len.saturating_add(8) {
        return Err(Error::InvalidArgument(format!(
            "checkpoint is truncated: {} payload bytes announced, {} present",
            len,
            (bytes.len() - header).saturating_sub(8)
        )));
    }
    let payload = &bytes[header..header + len as usize];
    let sum = u64::from_le_bytes(bytes[header + len as usize..].try_into().unwrap());
    if sum != fnv1a(payload) {
        return Err(Error::InvalidArgument(
            "checkpoint is corrupt: checksum mismatch".into(),
        ));
    }
    Ok(payload)
}

/// Writes `bytes` to `path` atomically: to `path.tmp`, flushed to disk, then renamed.
pub fn write_atomically(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let tmp = path.with_extension("tmp");
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_detects_truncation_and_corruption() {
        let payload: Vec<u8> = (0..1000u32).map(|i| (i * 7) as u8).collect();
        let sealed = seal(&payload);
        assert_eq!(open(&sealed).unwrap(), &payload[..]);
        for cut in [0, 5, 20, sealed.len() / 2, sealed.len() - 1] {
            assert!(open(&sealed[..cut]).is_err(), "cut at {cut}");
        }
        let mut bad = sealed.clone();
        bad[100] ^= 1;
        let e = open(&bad).unwrap_err();
        assert!(e.to_string().contains("checksum"), "{e}");
        let mut other = sealed;
        other[MAGIC.len()] = 9;
        assert!(open(&other).unwrap_err().to_string().contains("version"));
    }

    #[test]
    fn fnv1a_matches_the_published_vectors_and_is_the_same_fed_in_pieces() {
        // Test vectors of the FNV reference (64-bit FNV-1a of "", "a", "foobar").
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
        let mut h = Fnv1a::default();
        for piece in [&b"foo"[..], b"", b"ba", b"r"] {
            h.update(piece);
        }
        assert_eq!(h.value(), fnv1a(b"foobar"));
        let mut g = Fnv1a::from_value(fnv1a(b"foo"));
        g.update(b"bar");
        assert_eq!(g, h);
    }

    #[test]
    fn reader_refuses_lengths_beyond_the_data() {
        let mut w = Writer::default();
        w.u64(1 << 40); // a length far beyond the data
        let mut r = Reader::new(&w.buf);
        assert!(r.f64s("x").is_err());
    }
}
