//! FMU states (fmi2GetFMUstate & co.) and their byte form.
//!
//! Bytes: magic "TSFMU2S\0", format version (u32), GUID (u32 length + UTF-8), the snapshot
//! fields, then an FNV-1a 64 checksum of all preceding bytes; integers little-endian, f64 as bits.
//! Anything truncated, corrupted, of another version or of another FMU is rejected with a reason.

use crate::instance::{Clock, InstanceState};
use crate::mode::Mode;

pub(crate) const MAGIC: &[u8; 8] = b"TSFMU2S\0";
pub(crate) const VERSION: u32 = 1;

/// Everything that determines how an instance continues.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Snapshot {
    pub mode: Mode,
    pub clock: Clock,
    pub real: Vec<f64>,
    pub integer: Vec<i32>,
    pub boolean: Vec<bool>,
    /// The model's own state bytes (`Model::save_state`).
    pub extra: Vec<u8>,
}

pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// Recomputes the trailing checksum of serialized bytes (test hosts edit bytes, then reseal).
#[cfg(any(test, feature = "testing"))]
pub(crate) fn reseal(bytes: &mut [u8]) {
    let Some(n) = bytes.len().checked_sub(CHECKSUM_LEN) else {
        return;
    };
    let sum = fnv1a64(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
}

/// Bytes of the magic, the format version and the checksum: the least a state can have.
const MAGIC_LEN: usize = 8;
const VERSION_LEN: usize = 4;
const CHECKSUM_LEN: usize = 8;

fn put_u32(out: &mut Vec<u8>, x: usize) {
    out.extend_from_slice(&(x as u32).to_le_bytes());
}

impl Snapshot {
    pub fn serialize(&self, guid: &str) -> Vec<u8> {
        // 64 covers the fixed-size fields (header, mode, flags, 5 times, 4 counts, checksum).
        let mut o = Vec::with_capacity(
            64 + guid.len() + 8 * self.real.len() + 4 * self.integer.len() + self.extra.len(),
        );
        let c = &self.clock;
        o.extend_from_slice(MAGIC);
        o.extend_from_slice(&VERSION.to_le_bytes());
        put_u32(&mut o, guid.len());
        o.extend_from_slice(guid.as_bytes());
        o.push(self.mode.to_u8());
        let flags = c.dirty as u8
            | (c.terminated as u8) << 1
            | (c.stop_time.is_some() as u8) << 2
            | (c.tolerance.is_some() as u8) << 3;
        o.push(flags);
        for x in [
            c.time,
            c.start_time,
            c.stop_time.unwrap_or(0.0),
            c.tolerance.unwrap_or(0.0),
            c.last_successful_time,
        ] {
            o.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        put_u32(&mut o, self.real.len());
        for x in &self.real {
            o.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        put_u32(&mut o, self.integer.len());
        for x in &self.integer {
            o.extend_from_slice(&x.to_le_bytes());
        }
        put_u32(&mut o, self.boolean.len());
        o.extend(self.boolean.iter().map(|&b| b as u8));
        put_u32(&mut o, self.extra.len());
        o.extend_from_slice(&self.extra);
        let sum = fnv1a64(&o);
        o.extend_from_slice(&sum.to_le_bytes());
        o
    }

    /// Parses bytes made by `serialize` for this FMU (`guid`) with `counts` = (Reals, Integers,
    /// Booleans) of its table.
    pub fn deserialize(
        bytes: &[u8],
        guid: &str,
        counts: (usize, usize, usize),
    ) -> Result<Snapshot, String> {
        let mut r = Reader { b: bytes, i: 0 };
        if r.take(MAGIC_LEN, "magic")? != MAGIC {
            return Err("not an FMU state of this layer (bad magic)".into());
        }
        let version = r.u32("format version")?;
        if version != VERSION {
            return Err(format!(
                "format version {version} is not supported (this FMU writes {VERSION})"
            ));
        }
        if bytes.len() < MAGIC_LEN + VERSION_LEN + CHECKSUM_LEN {
            return Err(format!("truncated: {} bytes", bytes.len()));
        }
        let (body, sum) = bytes.split_at(bytes.len() - CHECKSUM_LEN);
        if fnv1a64(body) != u64::from_le_bytes(sum.try_into().unwrap()) {
            return Err("checksum mismatch: the bytes are corrupted or truncated".into());
        }
        r.b = body;
        let n = r.u32("GUID length")? as usize;
        let g = r.take(n, "GUID")?;
        if g != guid.as_bytes() {
            return Err(format!(
                "state of the FMU with GUID {}, not of this FMU ({guid})",
                String::from_utf8_lossy(g)
            ));
        }
        let mode_byte = r.take(1, "mode")?[0];
        let mode = Mode::from_u8(mode_byte).ok_or_else(|| format!("bad mode byte {mode_byte}"))?;
        let flags = r.take(1, "flags")?[0];
        if flags >> 4 != 0 {
            return Err(format!("bad flags byte {flags:#x}"));
        }
        let (time, start_time) = (r.f64("time")?, r.f64("start time")?);
        let (stop, tol, last) = (
            r.f64("stop time")?,
            r.f64("tolerance")?,
            r.f64("last successful time")?,
        );
        let nr = r.count("Reals", counts.0)?;
        let real = (0..nr).map(|_| r.f64("Real")).collect::<Result<_, _>>()?;
        let ni = r.count("Integers", counts.1)?;
        let integer = (0..ni)
            .map(|_| {
                r.take(4, "Integer")
                    .map(|b| i32::from_le_bytes(b.try_into().unwrap()))
            })
            .collect::<Result<_, _>>()?;
        let nb = r.count("Booleans", counts.2)?;
        let boolean = r
            .take(nb, "Booleans")?
            .iter()
            .map(|&b| match b {
                0 | 1 => Ok(b == 1),
                _ => Err(format!("bad Boolean byte {b}")),
            })
            .collect::<Result<_, _>>()?;
        let ne = r.u32("model state length")? as usize;
        let extra = r.take(ne, "model state")?.to_vec();
        if r.i != r.b.len() {
            return Err(format!(
                "{} unexpected bytes after the model state",
                r.b.len() - r.i
            ));
        }
        Ok(Snapshot {
            mode,
            clock: Clock {
                time,
                start_time,
                stop_time: (flags & 4 != 0).then_some(stop),
                tolerance: (flags & 8 != 0).then_some(tol),
                last_successful_time: last,
                dirty: flags & 1 != 0,
                terminated: flags & 2 != 0,
            },
            real,
            integer,
            boolean,
            extra,
        })
    }
}

/// Every value of a state to be restored must be one the FMU could hold: what fmi2SetReal and
/// fmi2SetInteger accept (finite, within [min, max]) and finite times, else the state is refused
/// (NaN in a Real or a NaN/inf time must not get in through crafted state bytes).
impl<M> InstanceState<M> {
    pub(crate) fn check_snapshot(&self, s: &Snapshot) -> Result<(), String> {
        let c = &s.clock;
        for (what, x) in [
            ("time", Some(c.time)),
            ("start time", Some(c.start_time)),
            ("last successful time", Some(c.last_successful_time)),
            ("stop time", c.stop_time),
            ("tolerance", c.tolerance),
        ] {
            if let Some(x) = x.filter(|x| !x.is_finite()) {
                return Err(format!("its {what} is {x}, not a finite number"));
            }
        }
        if let Some(stop) = c.stop_time.filter(|&stop| stop < c.start_time) {
            return Err(format!(
                "its stop time {stop} is before its start time {}",
                c.start_time
            ));
        }
        if let Some(tol) = c.tolerance.filter(|&t| t <= 0.0) {
            return Err(format!("its tolerance {tol} is not > 0"));
        }
        let starts = self.start_values.real_values();
        for (k, &x) in s.real.iter().enumerate() {
            let (lo, hi) = self.real_range[k];
            let name = &self.real_meta[k].name;
            // A non-finite start value (e.g. a limit of +inf meaning "none") is the model's own,
            // not something fmi2SetReal could have put there: it may come back as it was.
            if !x.is_finite() && x.to_bits() == starts.get(k).map_or(0, |s| s.to_bits()) {
                continue;
            }
            if !x.is_finite() {
                return Err(format!("Real {name} is {x}, not a finite number"));
            }
            if x < lo || x > hi {
                return Err(format!(
                    "Real {name} = {x} is outside [min, max] = [{lo}, {hi}]"
                ));
            }
        }
        for (k, &x) in s.integer.iter().enumerate() {
            let (lo, hi) = self.integer_range[k];
            if x < lo || x > hi {
                let name = &self.integer_meta[k].name;
                return Err(format!(
                    "Integer {name} = {x} is outside [min, max] = [{lo}, {hi}]"
                ));
            }
        }
        Ok(())
    }
}

struct Reader<'a> {
    b: &'a [u8],
    i: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self.i.checked_add(n).filter(|&e| e <= self.b.len());
        let end = end.ok_or_else(|| {
            format!(
                "truncated: {what} needs {n} bytes at byte {} of {}",
                self.i,
                self.b.len()
            )
        })?;
        let s = &self.b[self.i..end];
        self.i = end;
        Ok(s)
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    fn count(&mut self, what: &str, want: usize) -> Result<usize, String> {
        let n = self.u32(what)? as usize;
        if n != want {
            return Err(format!("has {n} {what}, this FMU has {want}"));
        }
        Ok(n)
    }
    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_bits(u64::from_le_bytes(
            self.take(8, what)?.try_into().unwrap(),
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Snapshot {
        Snapshot {
            mode: Mode::StepComplete,
            clock: Clock {
                time: 0.1 + 0.2,
                start_time: -0.0,
                stop_time: Some(10.0),
                tolerance: None,
                last_successful_time: 0.3,
                dirty: true,
                terminated: false,
            },
            real: vec![f64::MIN_POSITIVE, -1.5, f64::NAN],
            integer: vec![-7],
            boolean: vec![true, false],
            extra: b"model".to_vec(),
        }
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let s = sample();
        let b = s.serialize("{g}");
        let back = Snapshot::deserialize(&b, "{g}", (3, 1, 2)).unwrap();
        assert_eq!(
            back.real.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            s.real.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(back.clock.start_time.to_bits(), (-0.0f64).to_bits());
        assert_eq!(
            (back.clock.stop_time, back.clock.tolerance, back.clock.dirty),
            (Some(10.0), None, true)
        );
        assert_eq!(
            (back.integer, back.boolean, back.extra),
            (s.integer, s.boolean, s.extra)
        );
    }

    #[test]
    fn every_truncation_and_every_single_byte_corruption_is_rejected() {
        let b = sample().serialize("{g}");
        for n in 0..b.len() {
            assert!(
                Snapshot::deserialize(&b[..n], "{g}", (3, 1, 2)).is_err(),
                "truncated to {n}"
            );
        }
        for i in 0..b.len() {
            let mut c = b.clone();
            c[i] ^= 0x10;
            assert!(
                Snapshot::deserialize(&c, "{g}", (3, 1, 2)).is_err(),
                "byte {i} flipped"
            );
        }
    }

    #[test]
    fn other_fmu_version_or_table_is_named() {
        let b = sample().serialize("{g}");
        assert!(Snapshot::deserialize(&b, "{h}", (3, 1, 2))
            .unwrap_err()
            .contains("GUID {g}"));
        assert!(Snapshot::deserialize(&b, "{g}", (4, 1, 2))
            .unwrap_err()
            .contains("3 Reals"));
        let mut v2 = b.clone();
        v2[8] = 2;
        assert!(Snapshot::deserialize(&v2, "{g}", (3, 1, 2))
            .unwrap_err()
            .contains("version 2"));
    }

    #[test]
    fn reseal_makes_edited_bytes_pass_the_checksum_only() {
        let mut b = sample().serialize("{g}");
        let at = b.len() - 9; // the last byte of the model state
        b[at] ^= 1;
        assert!(Snapshot::deserialize(&b, "{g}", (3, 1, 2))
            .unwrap_err()
            .contains("checksum"));
        reseal(&mut b);
        let back = Snapshot::deserialize(&b, "{g}", (3, 1, 2)).unwrap();
        assert_eq!(back.extra, b"modem");
        reseal(&mut [0u8; 3]); // shorter than a checksum: left alone
    }
}
