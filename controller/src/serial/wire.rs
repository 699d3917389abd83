//! Little-endian numbers in and out of a payload, bit for bit.

use super::SerialError;

/// Little-endian writer into a fixed buffer.
pub struct Writer<'a> {
    buf: &'a mut [u8],
    n: usize,
}

impl<'a> Writer<'a> {
    /// Writes into `buf` from its start.
    pub fn new(buf: &'a mut [u8]) -> Self {
        Self { buf, n: 0 }
    }
    /// Bytes written.
    pub fn len(&self) -> usize {
        self.n
    }
    /// Nothing written yet.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// What was written.
    pub fn written(&self) -> &[u8] {
        &self.buf[..self.n]
    }
    fn put(&mut self, bytes: &[u8]) -> Result<(), SerialError> {
        let end = self.n + bytes.len();
        self.buf.get_mut(self.n..end).ok_or(SerialError::NoRoom)?.copy_from_slice(bytes);
        self.n = end;
        Ok(())
    }
    /// One byte.
    pub fn u8(&mut self, v: u8) -> Result<(), SerialError> {
        self.put(&[v])
    }
    /// A `u32`.
    pub fn u32(&mut self, v: u32) -> Result<(), SerialError> {
        self.put(&v.to_le_bytes())
    }
    /// A `u64`.
    pub fn u64(&mut self, v: u64) -> Result<(), SerialError> {
        self.put(&v.to_le_bytes())
    }
    /// An `f32`, bit for bit.
    pub fn f32(&mut self, v: f32) -> Result<(), SerialError> {
        self.put(&v.to_le_bytes())
    }
    /// An `f64`, bit for bit.
    pub fn f64(&mut self, v: f64) -> Result<(), SerialError> {
        self.put(&v.to_le_bytes())
    }
    /// An optional `f64`: a tag byte (0 none, 1 some) and the value when there is one.
    pub fn opt_f64(&mut self, v: Option<f64>) -> Result<(), SerialError> {
        match v {
            None => self.u8(0),
            Some(x) => {
                self.u8(1)?;
                self.f64(x)
            }
        }
    }
}

/// Little-endian reader of a payload.
pub struct Reader<'a> {
    buf: &'a [u8],
}

impl<'a> Reader<'a> {
    /// Reads `buf` from its start.
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf }
    }
    /// Fails unless everything was read.
    pub fn finish(&self) -> Result<(), SerialError> {
        if self.buf.is_empty() {
            Ok(())
        } else {
            Err(SerialError::TrailingBytes)
        }
    }
    fn take<const N: usize>(&mut self) -> Result<[u8; N], SerialError> {
        let (head, rest) = self.buf.split_at_checked(N).ok_or(SerialError::Truncated)?;
        self.buf = rest;
        let mut out = [0; N];
        out.copy_from_slice(head);
        Ok(out)
    }
    /// The rest, as bytes.
    pub fn rest(&mut self) -> &'a [u8] {
        core::mem::take(&mut self.buf)
    }
    /// One byte.
    pub fn u8(&mut self) -> Result<u8, SerialError> {
        Ok(self.take::<1>()?[0])
    }
    /// A `u32`.
    pub fn u32(&mut self) -> Result<u32, SerialError> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    /// A `u64`.
    pub fn u64(&mut self) -> Result<u64, SerialError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    /// An `f32`.
    pub fn f32(&mut self) -> Result<f32, SerialError> {
        Ok(f32::from_le_bytes(self.take()?))
    }
    /// An `f64`.
    pub fn f64(&mut self) -> Result<f64, SerialError> {
        Ok(f64::from_le_bytes(self.take()?))
    }
    /// An optional `f64` (see [`Writer::opt_f64`]).
    pub fn opt_f64(&mut self, what: &'static str) -> Result<Option<f64>, SerialError> {
        match self.u8()? {
            0 => Ok(None),
            1 => Ok(Some(self.f64()?)),
            _ => Err(SerialError::BadTag(what)),
        }
    }
}
