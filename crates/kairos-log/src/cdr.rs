//! CDR (OMG Common Data Representation, plain/XCDR1 as ROS 2 uses it) for the per-arm
//! high-rate topics, written and read by hand.
//!
//! A message is the 4-byte encapsulation header `00 01 00 00` (CDR_LE, options 0) and the
//! body: little-endian primitives, each aligned to its size **relative to the start of the
//! body** (f64/u64/i64 to 8, u32 to 4); a sequence (`float64[]`) is a u32 element count and
//! the elements (aligned only when there is at least one, as Fast-CDR, `mcap-ros2-support`
//! and Foxglove's `@foxglove/cdr` agree); a fixed array (`float64[2]`) is its elements; a
//! string is a u32 byte count including the terminating NUL, the UTF-8 bytes and the NUL.
//! Padding bytes are zero and nothing follows the last field, so the bytes are exactly what
//! `mcap_ros2`'s serializer produces from the same values (`tests/python/check_log.py`
//! re-encodes every message to check that).
//!
//! Absent values ([`ArmState::goal`], [`ArmState::error`]) are NaN, always the quiet NaN
//! `0x7ff8_0000_0000_0000`: the writer refuses non-finite numbers, so a NaN can only mean
//! "absent", and Foxglove's plots leave a gap there. An idle [`TbgState::task`] is -1.

use crate::records::{ArmCommand, ArmState, TbgState};

/// The encapsulation header: CDR, little endian, no options.
pub(crate) const HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Bits of the NaN written for an absent value.
const ABSENT: u64 = 0x7ff8_0000_0000_0000;

/// `task` of an idle arm.
const NO_TASK: i64 = -1;

/// Appends one CDR message to a byte buffer (which may hold earlier messages).
pub(crate) struct CdrWriter<'a> {
    buf: &'a mut Vec<u8>,
    /// Index in `buf` of the body's first byte: alignment is relative to it.
    origin: usize,
}

impl<'a> CdrWriter<'a> {
    /// Starts a message at the end of `buf` by writing the encapsulation header.
    pub(crate) fn new(buf: &'a mut Vec<u8>) -> Self {
        buf.extend_from_slice(&HEADER);
        let origin = buf.len();
        Self { buf, origin }
    }

    fn align(&mut self, size: usize) {
        let misalign = (self.buf.len() - self.origin) % size;
        if misalign != 0 {
            self.buf.resize(self.buf.len() + size - misalign, 0);
        }
    }

    fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn u64(&mut self, v: u64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn i64(&mut self, v: i64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }

    /// An element count; the writer's checks keep every count far below `u32::MAX`.
    fn len(&mut self, n: usize) {
        debug_assert!(u32::try_from(n).is_ok());
        self.u32(n as u32);
    }

    /// A fixed-length `float64[N]`.
    fn f64_array(&mut self, v: &[f64]) {
        if !v.is_empty() {
            self.align(8);
        }
        for x in v {
            self.buf.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }

    /// An unbounded `float64[]`.
    fn f64_seq(&mut self, v: &[f64]) {
        self.len(v.len());
        self.f64_array(v);
    }

    /// A `string` (the writer's checks exclude NUL bytes).
    fn string(&mut self, s: &str) {
        self.len(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
}

/// Why a CDR message could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct CdrError(pub(crate) String);

impl std::fmt::Display for CdrError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Reads one CDR_LE message.
pub(crate) struct CdrReader<'a> {
    /// The body (after the header).
    body: &'a [u8],
    pos: usize,
}

impl<'a> CdrReader<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Result<Self, CdrError> {
        match data {
            [0x00, 0x01, _, _, body @ ..] => Ok(Self { body, pos: 0 }),
            [a, b, _, _, ..] => Err(CdrError(format!(
                "encapsulation {a:02x} {b:02x}: only CDR_LE (00 01) is written here"
            ))),
            _ => Err(CdrError(format!(
                "{} bytes: shorter than the 4-byte encapsulation header",
                data.len()
            ))),
        }
    }

    fn take(&mut self, field: &str, n: usize) -> Result<&'a [u8], CdrError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.body.len());
        match end {
            Some(end) => {
                let s = &self.body[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(CdrError(format!(
                "{field}: needs {n} bytes at body offset {}, the body has {}",
                self.pos,
                self.body.len()
            ))),
        }
    }

    fn align(&mut self, field: &str, size: usize) -> Result<(), CdrError> {
        let misalign = self.pos % size;
        if misalign != 0 {
            self.take(field, size - misalign)?;
        }
        Ok(())
    }

    fn bytes8(&mut self, field: &str) -> Result<[u8; 8], CdrError> {
        self.align(field, 8)?;
        let mut b = [0u8; 8];
        b.copy_from_slice(self.take(field, 8)?);
        Ok(b)
    }

    fn u32(&mut self, field: &str) -> Result<u32, CdrError> {
        self.align(field, 4)?;
        let mut b = [0u8; 4];
        b.copy_from_slice(self.take(field, 4)?);
        Ok(u32::from_le_bytes(b))
    }

    fn u64(&mut self, field: &str) -> Result<u64, CdrError> {
        self.bytes8(field).map(u64::from_le_bytes)
    }

    fn i64(&mut self, field: &str) -> Result<i64, CdrError> {
        self.bytes8(field).map(i64::from_le_bytes)
    }

    fn f64(&mut self, field: &str) -> Result<f64, CdrError> {
        self.bytes8(field).map(f64::from_le_bytes)
    }

    fn f64_array<const N: usize>(&mut self, field: &str) -> Result<[f64; N], CdrError> {
        let mut out = [0.0; N];
        for x in &mut out {
            *x = self.f64(field)?;
        }
        Ok(out)
    }

    fn f64_seq(&mut self, field: &str) -> Result<Vec<f64>, CdrError> {
        let n = self.u32(field)? as usize;
        // A corrupt count must not allocate beyond what the message can hold.
        if n > (self.body.len() - self.pos) / 8 {
            return Err(CdrError(format!(
                "{field}: {n} elements do not fit in the {} bytes left",
                self.body.len() - self.pos
            )));
        }
        (0..n).map(|_| self.f64(field)).collect()
    }

    fn string(&mut self, field: &str) -> Result<String, CdrError> {
        let n = self.u32(field)? as usize;
        let bytes = self.take(field, n)?;
        // Serializers differ on the empty string: count 0, or 1 with the NUL.
        let text = match bytes {
            [] | [0] => &[][..],
            [text @ .., 0] => text,
            _ => return Err(CdrError(format!("{field}: not NUL-terminated"))),
        };
        String::from_utf8(text.to_vec()).map_err(|e| CdrError(format!("{field}: {e}")))
    }

    /// Succeeds when only zero padding (less than 8 bytes) is left.
    fn end(&self) -> Result<(), CdrError> {
        let rest = &self.body[self.pos..];
        if rest.len() < 8 && rest.iter().all(|&b| b == 0) {
            Ok(())
        } else {
            Err(CdrError(format!(
                "{} bytes after the last field",
                rest.len()
            )))
        }
    }
}

fn optional(v: f64) -> Option<f64> {
    (!v.is_nan()).then_some(v)
}

fn absent() -> f64 {
    f64::from_bits(ABSENT)
}

/// A record stored as CDR: its ros2msg schema and its encoding.
pub(crate) trait CdrRecord: Sized {
    /// Writes the record (checked by the writer first: finite numbers, task ≤ i64::MAX, a
    /// phase without NUL).
    fn encode(&self, w: &mut CdrWriter<'_>);
    fn decode(r: &mut CdrReader<'_>) -> Result<Self, CdrError>;

    /// Appends the record as one CDR message (header included) to `buf`.
    fn encode_into(&self, buf: &mut Vec<u8>) {
        self.encode(&mut CdrWriter::new(buf));
    }

    /// Decodes one whole CDR message.
    fn from_cdr(data: &[u8]) -> Result<Self, CdrError> {
        let mut r = CdrReader::new(data)?;
        let rec = Self::decode(&mut r)?;
        r.end()?;
        Ok(rec)
    }
}

impl CdrRecord for ArmState {
    fn encode(&self, w: &mut CdrWriter<'_>) {
        w.f64(self.t);
        w.u64(self.tick);
        w.f64_seq(&self.q);
        w.f64_seq(&self.qd);
        w.f64_array(&self.x);
        w.f64_array(&self.xd);
        w.f64_array(&self.goal.unwrap_or([absent(); 2]));
        w.f64(self.error.unwrap_or_else(absent));
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        let t = r.f64("t")?;
        let tick = r.u64("tick")?;
        let q = r.f64_seq("q")?;
        let qd = r.f64_seq("qd")?;
        let x = r.f64_array("x")?;
        let xd = r.f64_array("xd")?;
        let goal = match r.f64_array::<2>("goal")? {
            [a, b] if a.is_nan() && b.is_nan() => None,
            [a, b] if a.is_nan() || b.is_nan() => {
                return Err(CdrError(format!(
                    "goal = [{a}, {b}]: NaN (absent) in one coordinate only"
                )));
            }
            g => Some(g),
        };
        let error = optional(r.f64("error")?);
        Ok(Self {
            t,
            tick,
            q,
            qd,
            x,
            xd,
            goal,
            error,
        })
    }
}

impl CdrRecord for ArmCommand {
    fn encode(&self, w: &mut CdrWriter<'_>) {
        w.f64(self.t);
        w.u64(self.tick);
        w.f64_seq(&self.tau);
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Self {
            t: r.f64("t")?,
            tick: r.u64("tick")?,
            tau: r.f64_seq("tau")?,
        })
    }
}

impl CdrRecord for TbgState {
    fn encode(&self, w: &mut CdrWriter<'_>) {
        w.f64(self.t);
        w.u64(self.tick);
        debug_assert!(self.task.is_none_or(|k| i64::try_from(k).is_ok()));
        w.i64(self.task.map_or(NO_TASK, |k| k as i64));
        w.f64(self.xi);
        w.f64(self.s);
        w.f64(self.a);
        w.f64(self.zeta);
        w.f64(self.q_subtask);
        w.string(&self.phase);
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        let t = r.f64("t")?;
        let tick = r.u64("tick")?;
        let task = match r.i64("task")? {
            NO_TASK => None,
            k if k >= 0 => Some(k as u64),
            k => return Err(CdrError(format!("task = {k}: must be -1 (idle) or ≥ 0"))),
        };
        Ok(Self {
            t,
            tick,
            task,
            xi: r.f64("xi")?,
            s: r.f64("s")?,
            a: r.f64("a")?,
            zeta: r.f64("zeta")?,
            q_subtask: r.f64("q_subtask")?,
            phase: r.string("phase")?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(n: usize, goal: bool) -> ArmState {
        ArmState {
            t: 0.25,
            tick: 250,
            q: (0..n).map(|i| i as f64 * 0.5 - 1.0).collect(),
            qd: (0..n).map(|i| -(i as f64)).collect(),
            x: [1.0, -2.0],
            xd: [0.125, 0.0],
            goal: goal.then_some([0.5, 0.75]),
            error: goal.then_some(0.01),
        }
    }

    fn le(v: f64) -> [u8; 8] {
        v.to_le_bytes()
    }

    #[test]
    fn arm_state_layout_is_cdr_le_with_body_relative_alignment() {
        let mut buf = vec![0xaa; 3]; // an earlier message's tail: alignment ignores it
        state(3, true).encode_into(&mut buf);
        let m = &buf[3..];
        assert_eq!(m[..4], HEADER);
        let b = &m[4..];
        assert_eq!(b[0..8], le(0.25));
        assert_eq!(b[8..16], 250u64.to_le_bytes());
        assert_eq!(b[16..20], 3u32.to_le_bytes());
        assert_eq!(b[20..24], [0; 4], "padding to 8 before the f64 elements");
        assert_eq!(b[24..32], le(-1.0));
        assert_eq!(b[40..48], le(0.0));
        assert_eq!(b[48..52], 3u32.to_le_bytes());
        assert_eq!(b[56..64], le(-0.0));
        assert_eq!(b[72..80], le(-2.0));
        assert_eq!(b[80..88], le(1.0), "x[0]");
        assert_eq!(b[112..120], le(0.5), "goal[0]");
        assert_eq!(b[128..136], le(0.01), "error");
        assert_eq!(b.len(), 136);
        assert_eq!(ArmState::from_cdr(m).unwrap(), state(3, true));
    }

    #[test]
    fn absent_goal_and_error_are_quiet_nan() {
        let mut buf = Vec::new();
        state(2, false).encode_into(&mut buf);
        let b = &buf[4..];
        let nan = ABSENT.to_le_bytes();
        assert_eq!(b[96..104], nan);
        assert_eq!(b[104..112], nan);
        assert_eq!(b[112..120], nan);
        assert_eq!(ArmState::from_cdr(&buf).unwrap(), state(2, false));
    }

    #[test]
    fn tbg_string_is_last_and_nul_terminated() {
        let r = TbgState {
            t: 1.0,
            tick: 1000,
            task: None,
            phase: "hold".into(),
            xi: 1.0,
            s: 1.0,
            a: 0.5,
            zeta: 0.5,
            q_subtask: 0.0,
        };
        let mut buf = Vec::new();
        r.encode_into(&mut buf);
        let b = &buf[4..];
        assert_eq!(b[16..24], (-1i64).to_le_bytes());
        assert_eq!(b[64..68], 5u32.to_le_bytes());
        assert_eq!(&b[68..], b"hold\0");
        assert_eq!(TbgState::from_cdr(&buf).unwrap(), r);
        let empty = TbgState {
            phase: String::new(),
            task: Some(7),
            ..r
        };
        buf.clear();
        empty.encode_into(&mut buf);
        assert_eq!(&buf[4 + 64..], [1, 0, 0, 0, 0]);
        assert_eq!(TbgState::from_cdr(&buf).unwrap(), empty);
    }

    #[test]
    fn empty_sequence_has_no_element_padding() {
        let c = ArmCommand {
            t: 0.0,
            tick: 0,
            tau: vec![],
        };
        let mut buf = Vec::new();
        c.encode_into(&mut buf);
        assert_eq!(buf.len(), 4 + 20);
        assert_eq!(ArmCommand::from_cdr(&buf).unwrap(), c);
    }

    #[test]
    fn corrupt_messages_are_refused_with_a_reason() {
        let mut buf = Vec::new();
        state(3, true).encode_into(&mut buf);
        let err = |data: &[u8]| ArmState::from_cdr(data).unwrap_err().0;
        assert!(err(&buf[..2]).contains("header"));
        let mut be = buf.clone();
        be[1] = 0;
        assert!(err(&be).contains("CDR_LE"));
        assert!(err(&buf[..buf.len() - 1]).contains("error"));
        let mut huge = buf.clone();
        huge[4 + 16..4 + 20].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(err(&huge).contains("do not fit"));
        let mut extra = buf.clone();
        extra.extend_from_slice(&[1, 2]);
        assert!(err(&extra).contains("after the last field"));
        let mut padded = buf.clone();
        padded.extend_from_slice(&[0, 0, 0, 0]);
        assert_eq!(ArmState::from_cdr(&padded).unwrap(), state(3, true));
        let mut half_goal = buf.clone();
        half_goal[4 + 112..4 + 120].copy_from_slice(&ABSENT.to_le_bytes());
        assert!(err(&half_goal).contains("one coordinate"));
    }
}
