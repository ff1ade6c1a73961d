//! Plain CDR as ROS 2 writes it (XCDR1, little-endian): a 4-byte encapsulation header,
//! then each primitive aligned to its own size counted from after the header, strings as
//! a length (with the NUL) and the bytes and a NUL, sequences as a count and elements.
//! One buffer, cleared and refilled per message: no allocation once it has grown.

/// A CDR message being written.
#[derive(Clone, Debug, Default)]
pub struct Cdr {
    buf: Vec<u8>,
}

/// CDR_LE: plain CDR, little-endian, no options.
const ENCAPSULATION: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

impl Cdr {
    /// Starts a new message (the previous one's bytes are dropped).
    pub fn begin(&mut self) -> &mut Self {
        self.buf.clear();
        self.buf.extend_from_slice(&ENCAPSULATION);
        self
    }

    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }

    fn align(&mut self, size: usize) {
        let offset = self.buf.len() - ENCAPSULATION.len();
        let pad = (size - offset % size) % size;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.buf.push(v);
        self
    }

    pub fn bool(&mut self, v: bool) -> &mut Self {
        self.u8(v as u8)
    }

    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    pub fn f32(&mut self, v: f32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    pub fn string(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        self
    }

    /// A sequence's element count; the elements follow.
    pub fn count(&mut self, n: usize) -> &mut Self {
        self.u32(n as u32)
    }

    pub fn f64s(&mut self, values: &[f64]) -> &mut Self {
        self.count(values.len());
        for &v in values {
            self.f64(v);
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The layout by hand: header, a string, one pad byte to the next double, the double.
    #[test]
    fn strings_and_doubles_are_aligned_from_after_the_header() {
        let mut c = Cdr::default();
        c.begin().string("ab").f64(1.5);
        let mut want = vec![0, 1, 0, 0, 3, 0, 0, 0, b'a', b'b', 0];
        want.push(0); // 7 bytes of body → pad to 8
        want.extend_from_slice(&1.5f64.to_le_bytes());
        assert_eq!(c.bytes(), &want[..]);
    }
}
