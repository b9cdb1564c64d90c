//! Checkpoints: the state a step reads, written as bytes and read back bit for bit.
//!
//! The encoding is little-endian and self-checking: every array is a *section* with a
//! four-byte tag and its length, so a checkpoint of another case (another particle count), a
//! truncated file or one written by another format is refused with the section that did not
//! fit instead of being read into the wrong place. Values go in by their bits (`f64` NaN
//! payloads included), so a restored solver continues with the same bits as one that never
//! stopped.
//!
//! The core writes through a caller-supplied byte sink ([`Writer`]) and reads from a byte
//! slice ([`Reader`]): no allocation. The host adds the file's header, its checksum and
//! the atomic rename (`host-cli/src/run/checkpoint.rs`).

use crate::event::{Event, EventKind};

/// Version of the core's part of the checkpoint format (raise it whenever a section changes).
pub const FORMAT: u32 = 3;

/// Why a checkpoint could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CheckpointError {
    /// The bytes ended inside section `section`.
    Truncated {
        /// The section being read.
        section: [u8; 4],
    },
    /// Section `expected` was due but the bytes hold `found`.
    Section {
        /// The section due.
        expected: [u8; 4],
        /// The tag found.
        found: [u8; 4],
    },
    /// Section `section` holds `found` values where this solver has `expected`: a
    /// checkpoint of another case.
    Length {
        /// The section.
        section: [u8; 4],
        /// Values this solver holds.
        expected: u64,
        /// Values in the checkpoint.
        found: u64,
    },
    /// A value of section `section` is not one this format writes (an enum tag, a flag, a
    /// count beyond a capacity).
    Value {
        /// The section.
        section: [u8; 4],
    },
    /// The checkpoint's scalars do not describe this solver (dimension, step, counts).
    Mismatch {
        /// What differs.
        what: &'static str,
    },
}

fn tag_str(t: &[u8; 4]) -> &str {
    core::str::from_utf8(t).unwrap_or("????")
}

impl core::fmt::Display for CheckpointError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CheckpointError::Truncated { section } => {
                write!(f, "the checkpoint ends inside section `{}`", tag_str(section))
            }
            CheckpointError::Section { expected, found } => write!(
                f,
                "section `{}` expected, `{}` found (another format or a corrupted file)",
                tag_str(expected),
                tag_str(found)
            ),
            CheckpointError::Length {
                section,
                expected,
                found,
            } => write!(
                f,
                "section `{}` holds {found} values, this case has {expected} (a checkpoint of another case)",
                tag_str(section)
            ),
            CheckpointError::Value { section } => write!(
                f,
                "section `{}` holds a value this format never writes (a corrupted file)",
                tag_str(section)
            ),
            CheckpointError::Mismatch { what } => {
                write!(f, "the checkpoint's {what} differs from this case's")
            }
        }
    }
}

/// Writes values into a byte sink.
pub struct Writer<'s> {
    sink: &'s mut dyn FnMut(&[u8]),
    bytes: u64,
}

impl<'s> Writer<'s> {
    /// A writer that hands every encoded piece to `sink`, in order.
    pub fn new(sink: &'s mut dyn FnMut(&[u8])) -> Self {
        Self { sink, bytes: 0 }
    }
    /// Bytes written so far.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }
    /// Raw bytes.
    pub fn raw(&mut self, b: &[u8]) {
        (self.sink)(b);
        self.bytes += b.len() as u64;
    }
    /// Start section `tag`.
    pub fn section(&mut self, tag: &[u8; 4]) {
        self.raw(tag);
    }
    /// A value.
    pub fn put<T: Field>(&mut self, v: &T) {
        v.put(self);
    }
    /// A section holding the `f64` slice `v` (tag, length, values).
    pub fn f64s(&mut self, tag: &[u8; 4], v: &[f64]) {
        self.section(tag);
        self.put(&(v.len() as u64));
        // in blocks, so the sink sees few calls
        let mut buf = [0u8; 512];
        for c in v.chunks(64) {
            for (i, x) in c.iter().enumerate() {
                buf[8 * i..8 * i + 8].copy_from_slice(&x.to_bits().to_le_bytes());
            }
            self.raw(&buf[..8 * c.len()]);
        }
    }
    /// A section holding the `u32` slice `v`.
    pub fn u32s(&mut self, tag: &[u8; 4], v: &[u32]) {
        self.section(tag);
        self.put(&(v.len() as u64));
        let mut buf = [0u8; 512];
        for c in v.chunks(128) {
            for (i, x) in c.iter().enumerate() {
                buf[4 * i..4 * i + 4].copy_from_slice(&x.to_le_bytes());
            }
            self.raw(&buf[..4 * c.len()]);
        }
    }
    /// A section holding the byte string `v` (length first).
    pub fn bytes_section(&mut self, tag: &[u8; 4], v: &[u8]) {
        self.section(tag);
        self.put(&(v.len() as u64));
        self.raw(v);
    }
}

/// Reads values from a byte slice.
pub struct Reader<'b> {
    buf: &'b [u8],
    pos: usize,
    /// The section being read (for the errors).
    at: [u8; 4],
}

impl<'b> Reader<'b> {
    /// A reader over `buf`.
    pub fn new(buf: &'b [u8]) -> Self {
        Self {
            buf,
            pos: 0,
            at: *b"    ",
        }
    }
    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
    /// The next `n` bytes.
    pub fn raw(&mut self, n: usize) -> Result<&'b [u8], CheckpointError> {
        if self.remaining() < n {
            return Err(CheckpointError::Truncated { section: self.at });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    /// Expect section `tag`.
    pub fn section(&mut self, tag: &[u8; 4]) -> Result<(), CheckpointError> {
        self.at = *tag;
        let found = self.raw(4)?;
        if found != tag {
            let mut f = [0u8; 4];
            f.copy_from_slice(found);
            return Err(CheckpointError::Section {
                expected: *tag,
                found: f,
            });
        }
        Ok(())
    }
    /// A value.
    pub fn get<T: Field>(&mut self) -> Result<T, CheckpointError> {
        T::get(self)
    }
    /// A value that fails as [`CheckpointError::Value`] of the current section.
    pub fn bad<T>(&self) -> Result<T, CheckpointError> {
        Err(CheckpointError::Value { section: self.at })
    }
    fn len_of(&mut self, tag: &[u8; 4], expected: usize) -> Result<(), CheckpointError> {
        self.section(tag)?;
        let n: u64 = self.get()?;
        if n != expected as u64 {
            return Err(CheckpointError::Length {
                section: *tag,
                expected: expected as u64,
                found: n,
            });
        }
        Ok(())
    }
    /// Section `tag` into `out` (its length must be `out`'s).
    pub fn f64s_into(&mut self, tag: &[u8; 4], out: &mut [f64]) -> Result<(), CheckpointError> {
        self.len_of(tag, out.len())?;
        let b = self.raw(8 * out.len())?;
        for (x, c) in out.iter_mut().zip(b.chunks_exact(8)) {
            let mut a = [0u8; 8];
            a.copy_from_slice(c);
            *x = f64::from_bits(u64::from_le_bytes(a));
        }
        Ok(())
    }
    /// Section `tag` into `out` (its length must be `out`'s).
    pub fn u32s_into(&mut self, tag: &[u8; 4], out: &mut [u32]) -> Result<(), CheckpointError> {
        self.len_of(tag, out.len())?;
        let b = self.raw(4 * out.len())?;
        for (x, c) in out.iter_mut().zip(b.chunks_exact(4)) {
            let mut a = [0u8; 4];
            a.copy_from_slice(c);
            *x = u32::from_le_bytes(a);
        }
        Ok(())
    }
    /// Whether the next section is `tag` (nothing is read).
    pub fn next_is(&self, tag: &[u8; 4]) -> bool {
        self.buf.get(self.pos..self.pos + 4) == Some(&tag[..])
    }
    /// Section `tag` of `n` `f64` values, read past unseen.
    pub fn skip_f64s(&mut self, tag: &[u8; 4], n: usize) -> Result<(), CheckpointError> {
        self.len_of(tag, n)?;
        self.raw(8 * n)?;
        Ok(())
    }
    /// Section `tag` of `n` `u32` values, each handed to `f` in order.
    pub fn u32s_each(
        &mut self,
        tag: &[u8; 4],
        n: usize,
        f: &mut dyn FnMut(usize, u32),
    ) -> Result<(), CheckpointError> {
        self.len_of(tag, n)?;
        let b = self.raw(4 * n)?;
        for (i, c) in b.chunks_exact(4).enumerate() {
            let mut a = [0u8; 4];
            a.copy_from_slice(c);
            f(i, u32::from_le_bytes(a));
        }
        Ok(())
    }
    /// A byte-string section.
    pub fn bytes_section(&mut self, tag: &[u8; 4]) -> Result<&'b [u8], CheckpointError> {
        self.section(tag)?;
        let n: u64 = self.get()?;
        if n > self.remaining() as u64 {
            return Err(CheckpointError::Truncated { section: *tag });
        }
        self.raw(n as usize)
    }
}

/// A value with a fixed encoding.
pub trait Field: Sized {
    /// Write it.
    fn put(&self, w: &mut Writer<'_>);
    /// Read it back.
    fn get(r: &mut Reader<'_>) -> Result<Self, CheckpointError>;
}

macro_rules! le_field {
    ($t:ty, $n:expr) => {
        impl Field for $t {
            fn put(&self, w: &mut Writer<'_>) {
                w.raw(&self.to_le_bytes());
            }
            fn get(r: &mut Reader<'_>) -> Result<Self, CheckpointError> {
                let mut a = [0u8; $n];
                a.copy_from_slice(r.raw($n)?);
                Ok(<$t>::from_le_bytes(a))
            }
        }
    };
}
le_field!(u32, 4);
le_field!(u64, 8);

impl Field for f64 {
    fn put(&self, w: &mut Writer<'_>) {
        w.put(&self.to_bits());
    }
    fn get(r: &mut Reader<'_>) -> Result<Self, CheckpointError> {
        Ok(f64::from_bits(r.get()?))
    }
}

impl Field for bool {
    fn put(&self, w: &mut Writer<'_>) {
        w.raw(&[*self as u8]);
    }
    fn get(r: &mut Reader<'_>) -> Result<Self, CheckpointError> {
        match r.raw(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            _ => r.bad(),
        }
    }
}

impl<const N: usize> Field for [f64; N] {
    fn put(&self, w: &mut Writer<'_>) {
        for x in self {
            w.put(x);
        }
    }
    fn get(r: &mut Reader<'_>) -> Result<Self, CheckpointError> {
        let mut a = [0.0; N];
        for x in a.iter_mut() {
            *x = r.get()?;
        }
        Ok(a)
    }
}

impl<T: Field> Field for Option<T> {
    fn put(&self, w: &mut Writer<'_>) {
        match self {
            None => w.put(&false),
            Some(v) => {
                w.put(&true);
                w.put(v);
            }
        }
    }
    fn get(r: &mut Reader<'_>) -> Result<Self, CheckpointError> {
        Ok(if r.get::<bool>()? {
            Some(r.get()?)
        } else {
            None
        })
    }
}

impl<A: Field, B: Field> Field for (A, B) {
    fn put(&self, w: &mut Writer<'_>) {
        w.put(&self.0);
        w.put(&self.1);
    }
    fn get(r: &mut Reader<'_>) -> Result<Self, CheckpointError> {
        Ok((r.get()?, r.get()?))
    }
}

/// A fixed-capacity sequence: its length (`u32`, at most the capacity), then its items in
/// order; `$push` appends one item when reading.
macro_rules! sequence_field {
    ($ty:ident, $push:ident) => {
        impl<T: Field, const N: usize> Field for heapless::$ty<T, N> {
            fn put(&self, w: &mut Writer<'_>) {
                w.put(&(self.len() as u32));
                for v in self.iter() {
                    w.put(v);
                }
            }
            fn get(r: &mut Reader<'_>) -> Result<Self, CheckpointError> {
                let n: u32 = r.get()?;
                if n as usize > N {
                    return r.bad();
                }
                let mut out = heapless::$ty::new();
                for _ in 0..n {
                    let _ = out.$push(r.get()?);
                }
                Ok(out)
            }
        }
    };
}
sequence_field!(Vec, push);
sequence_field!(Deque, push_back);

impl Field for Event {
    fn put(&self, w: &mut Writer<'_>) {
        w.put(&self.time);
        w.put(&self.point);
        w.put(&(self.kind as u32));
        w.put(&self.at);
    }
    fn get(r: &mut Reader<'_>) -> Result<Self, CheckpointError> {
        let time = r.get()?;
        let point = r.get()?;
        let Some(kind) = EventKind::from_code(r.get()?) else {
            return r.bad();
        };
        Ok(Event {
            time,
            point,
            kind,
            at: r.get()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_by_their_bits() {
        let mut buf = [0u8; 256];
        let mut n = 0usize;
        let mut sink = |b: &[u8]| {
            buf[n..n + b.len()].copy_from_slice(b);
            n += b.len();
        };
        let mut w = Writer::new(&mut sink);
        let nan = f64::from_bits(0x7ff8_0000_dead_beef);
        w.f64s(b"TEST", &[1.5, -0.0, nan]);
        w.put(&Some((3u32, true)));
        w.put(&None::<f64>);
        let written = w.bytes() as usize;
        let mut r = Reader::new(&buf[..written]);
        let mut out = [0.0; 3];
        r.f64s_into(b"TEST", &mut out).unwrap();
        assert_eq!(out[0], 1.5);
        assert_eq!(out[1].to_bits(), (-0.0f64).to_bits());
        assert_eq!(out[2].to_bits(), nan.to_bits());
        assert_eq!(r.get::<Option<(u32, bool)>>().unwrap(), Some((3, true)));
        assert_eq!(r.get::<Option<f64>>().unwrap(), None);
        assert_eq!(r.remaining(), 0);
        // the wrong length, the wrong tag, truncation
        let mut short = [0.0; 2];
        assert!(matches!(
            Reader::new(&buf[..written]).f64s_into(b"TEST", &mut short),
            Err(CheckpointError::Length {
                expected: 2,
                found: 3,
                ..
            })
        ));
        assert!(matches!(
            Reader::new(&buf[..written]).f64s_into(b"TSET", &mut out),
            Err(CheckpointError::Section { .. })
        ));
        assert!(matches!(
            Reader::new(&buf[..20]).f64s_into(b"TEST", &mut out),
            Err(CheckpointError::Truncated { .. })
        ));
    }
}
