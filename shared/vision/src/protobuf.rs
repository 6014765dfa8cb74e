//! Just enough of the protobuf wire format to read ssl-vision's detection messages: varint,
//! 64-bit, length-delimited and 32-bit fields; unknown fields are skipped.

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    #[error("message ends inside a field (at byte {at} of {len})")]
    Truncated { at: usize, len: usize },
    #[error("varint longer than 10 bytes at byte {at}")]
    VarintTooLong { at: usize },
    #[error("unsupported wire type {wire_type} for field {field} at byte {at}")]
    BadWireType {
        wire_type: u8,
        field: u32,
        at: usize,
    },
}

/// One field's value as it appears on the wire.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    Varint(u64),
    Fixed64(u64),
    Bytes(&'a [u8]),
    Fixed32(u32),
}

impl<'a> Value<'a> {
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Fixed64(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }
    pub fn as_f32(&self) -> Option<f32> {
        match *self {
            Value::Fixed32(bits) => Some(f32::from_bits(bits)),
            _ => None,
        }
    }
    pub fn as_u32(&self) -> Option<u32> {
        match *self {
            Value::Varint(v) => u32::try_from(v).ok(),
            _ => None,
        }
    }
    pub fn as_bytes(&self) -> Option<&'a [u8]> {
        match *self {
            Value::Bytes(b) => Some(b),
            _ => None,
        }
    }
}

/// Iterates over the fields of one message: `(field number, value)`.
pub struct Fields<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Fields<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    fn varint(&mut self) -> Result<u64, WireError> {
        let start = self.pos;
        let mut value = 0u64;
        for shift in 0..10 {
            let Some(&byte) = self.buf.get(self.pos) else {
                return Err(WireError::Truncated {
                    at: self.pos,
                    len: self.buf.len(),
                });
            };
            self.pos += 1;
            value |= u64::from(byte & 0x7f) << (7 * shift);
            if byte & 0x80 == 0 {
                return Ok(value);
            }
        }
        Err(WireError::VarintTooLong { at: start })
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], WireError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(end) => {
                let out = &self.buf[self.pos..end];
                self.pos = end;
                Ok(out)
            }
            None => Err(WireError::Truncated {
                at: self.pos,
                len: self.buf.len(),
            }),
        }
    }

    fn field(&mut self) -> Result<(u32, Value<'a>), WireError> {
        let at = self.pos;
        let key = self.varint()?;
        let field = (key >> 3) as u32;
        let wire_type = (key & 7) as u8;
        let value = match wire_type {
            0 => Value::Varint(self.varint()?),
            1 => Value::Fixed64(u64::from_le_bytes(
                self.take(8)?.try_into().expect("took 8 bytes"),
            )),
            2 => {
                let len = self.varint()?;
                let len = usize::try_from(len).map_err(|_| WireError::Truncated {
                    at: self.pos,
                    len: self.buf.len(),
                })?;
                Value::Bytes(self.take(len)?)
            }
            5 => Value::Fixed32(u32::from_le_bytes(
                self.take(4)?.try_into().expect("took 4 bytes"),
            )),
            _ => {
                return Err(WireError::BadWireType {
                    wire_type,
                    field,
                    at,
                });
            }
        };
        Ok((field, value))
    }
}

impl<'a> Iterator for Fields<'a> {
    type Item = Result<(u32, Value<'a>), WireError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.pos >= self.buf.len() {
            return None;
        }
        let item = self.field();
        if item.is_err() {
            // Nothing after a broken field can be trusted.
            self.pos = self.buf.len();
        }
        Some(item)
    }
}

#[cfg(test)]
pub(crate) mod encode {
    //! A writer for tests: builds messages byte by byte.
    pub fn varint(out: &mut Vec<u8>, mut v: u64) {
        loop {
            let byte = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                out.push(byte);
                return;
            }
            out.push(byte | 0x80);
        }
    }
    pub fn key(out: &mut Vec<u8>, field: u32, wire_type: u8) {
        varint(out, (u64::from(field) << 3) | u64::from(wire_type));
    }
    pub fn uint(out: &mut Vec<u8>, field: u32, v: u64) {
        key(out, field, 0);
        varint(out, v);
    }
    pub fn double(out: &mut Vec<u8>, field: u32, v: f64) {
        key(out, field, 1);
        out.extend_from_slice(&v.to_le_bytes());
    }
    pub fn float(out: &mut Vec<u8>, field: u32, v: f32) {
        key(out, field, 5);
        out.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bytes(out: &mut Vec<u8>, field: u32, b: &[u8]) {
        key(out, field, 2);
        varint(out, b.len() as u64);
        out.extend_from_slice(b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_each_wire_type_and_skips_nothing() {
        let mut m = Vec::new();
        encode::uint(&mut m, 1, 300);
        encode::double(&mut m, 2, 1.5);
        encode::bytes(&mut m, 6, b"abc");
        encode::float(&mut m, 3, -2.25);
        let fields: Vec<_> = Fields::new(&m).collect::<Result<_, _>>().unwrap();
        assert_eq!(fields.len(), 4);
        assert_eq!(fields[0], (1, Value::Varint(300)));
        assert_eq!(fields[1].1.as_f64(), Some(1.5));
        assert_eq!(fields[2].1.as_bytes(), Some(&b"abc"[..]));
        assert_eq!(fields[3].1.as_f32(), Some(-2.25));
    }

    #[test]
    fn a_length_past_the_end_is_an_error_not_a_panic() {
        let mut m = Vec::new();
        encode::key(&mut m, 6, 2);
        encode::varint(&mut m, 1_000_000);
        m.extend_from_slice(b"short");
        let err = Fields::new(&m).next().unwrap().unwrap_err();
        assert!(matches!(err, WireError::Truncated { .. }), "{err:?}");
    }

    #[test]
    fn groups_are_refused() {
        let mut m = Vec::new();
        encode::key(&mut m, 4, 3);
        let err = Fields::new(&m).next().unwrap().unwrap_err();
        assert!(matches!(err, WireError::BadWireType { wire_type: 3, .. }));
    }
}
