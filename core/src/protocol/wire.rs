//! Field-level wire syntax shared by both directions: decimal numbers, integers, text, and a cursor
//! over the comma-separated fields of a body.

use super::error::ProtocolError;
use super::message::Seq;

/// A decimal field: its name, its inclusive range and how to describe it in errors.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DecSpec {
    pub name: &'static str,
    pub min: f64,
    pub max: f64,
    pub expected: &'static str,
    /// Angles that are wrapped into `(-180, 180]` when encoded instead of clamped.
    pub wraps: bool,
}

const fn dec(name: &'static str, min: f64, max: f64, expected: &'static str) -> DecSpec {
    DecSpec {
        name,
        min,
        max,
        expected,
        wraps: false,
    }
}

const fn angle(name: &'static str, expected: &'static str) -> DecSpec {
    DecSpec {
        name,
        min: -180.0,
        max: 180.0,
        expected,
        wraps: true,
    }
}

/// Largest magnitude of an odometry coordinate or an accumulated motion (10 km).
const FAR_CM: f64 = 999_999.9;

pub(crate) const RATE_HZ: DecSpec = dec("rate_hz", 0.0, 50.0, "a rate in Hz from 0 to 50");
pub(crate) const STEP_CM: DecSpec = dec(
    "distance_cm",
    -1000.0,
    1000.0,
    "a distance in cm from -1000 to 1000",
);
pub(crate) const TURN_DEG: DecSpec = dec(
    "angle_deg",
    -360.0,
    360.0,
    "an angle in degrees from -360 to 360",
);
pub(crate) const LEFT_CM_S: DecSpec = dec(
    "left_cm_s",
    -500.0,
    500.0,
    "a wheel speed in cm/s from -500 to 500",
);
pub(crate) const RIGHT_CM_S: DecSpec = DecSpec {
    name: "right_cm_s",
    ..LEFT_CM_S
};
pub(crate) const BEARING_DEG: DecSpec =
    angle("bearing_deg", "a bearing in degrees from -180 to 180");
pub(crate) const RANGE_CM: DecSpec = dec("range_cm", 0.0, 1000.0, "a range in cm from 0 to 1000");
pub(crate) const MAX_RANGE_CM: DecSpec = dec(
    "max_range_cm",
    0.1,
    1000.0,
    "a maximum range in cm from 0.1 to 1000",
);
pub(crate) const WHEEL_BASE_CM: DecSpec = dec(
    "wheel_base_cm",
    0.1,
    1000.0,
    "a wheel base in cm from 0.1 to 1000",
);
pub(crate) const DONE_CM: DecSpec = dec(
    "distance_cm",
    -FAR_CM,
    FAR_CM,
    "a distance in cm from -999999.9 to 999999.9",
);
pub(crate) const DONE_DEG: DecSpec = dec(
    "angle_deg",
    -FAR_CM,
    FAR_CM,
    "an angle in degrees from -999999.9 to 999999.9",
);
pub(crate) const X_CM: DecSpec = dec(
    "x_cm",
    -FAR_CM,
    FAR_CM,
    "a coordinate in cm from -999999.9 to 999999.9",
);
pub(crate) const Y_CM: DecSpec = DecSpec {
    name: "y_cm",
    ..X_CM
};
pub(crate) const HEADING_DEG: DecSpec =
    angle("heading_deg", "a heading in degrees from -180 to 180");

/// `x` wrapped into `(-180, 180]` (degrees).
fn wrap_deg(x: f64) -> f64 {
    let r = libm::fmod(180.0 - x, 360.0);
    let r = if r < 0.0 { r + 360.0 } else { r };
    180.0 - r
}

/// Appends `x` in the canonical wire form of `spec`: clamped (or wrapped) into the field's range,
/// rounded to a tenth, no trailing `.0`, no `-0`. NaN becomes the field's minimum.
pub(crate) fn push_dec(out: &mut String, x: f64, spec: DecSpec) {
    let x = if x.is_nan() {
        spec.min
    } else if spec.wraps && x.is_finite() {
        wrap_deg(x)
    } else {
        x.clamp(spec.min, spec.max)
    };
    // |x| <= 1e6, so the tenths fit an i64 exactly.
    let tenths = libm::round(x * 10.0) as i64;
    let tenths = tenths.clamp(
        libm::round(spec.min * 10.0) as i64,
        libm::round(spec.max * 10.0) as i64,
    );
    if tenths < 0 {
        out.push('-');
    }
    let mag = tenths.unsigned_abs();
    out.push_str(&(mag / 10).to_string());
    if mag % 10 != 0 {
        out.push('.');
        out.push(char::from(b'0' + (mag % 10) as u8));
    }
}

/// Appends an unsigned integer.
pub(crate) fn push_uint(out: &mut String, x: u64) {
    out.push_str(&x.to_string());
}

/// Whether a byte may appear in a body.
pub(crate) fn is_body_byte(b: u8) -> bool {
    (0x20..=0x7E).contains(&b) && b != b'$' && b != b'*'
}

/// Appends `text` with every character a body may not hold (and `,` unless `allow_comma`)
/// replaced by `?`, truncated to `max_len` bytes.
pub(crate) fn push_text(out: &mut String, text: &str, allow_comma: bool, max_len: usize) {
    for c in text.chars().take(max_len) {
        let ok = u8::try_from(c)
            .map(|b| is_body_byte(b) && (allow_comma || b != b','))
            .unwrap_or(false);
        out.push(if ok { c } else { '?' });
    }
}

/// At most 32 bytes of a field, for error messages.
fn excerpt(s: &str) -> String {
    s.chars().take(32).collect()
}

/// A cursor over the comma-separated fields of a body whose bytes are already known to be
/// printable ASCII.
#[derive(Debug)]
pub(crate) struct Fields<'a> {
    body: &'a str,
    /// Byte index into `body` of the next field, `None` when every field has been read.
    next: Option<usize>,
    line_offset: u64,
    seq: Option<Seq>,
}

impl<'a> Fields<'a> {
    pub(crate) fn new(body: &'a str, line_offset: u64) -> Self {
        Self {
            body,
            next: Some(0),
            line_offset,
            seq: None,
        }
    }

    /// Column in the line of a byte index into the body (the `$` is column 0).
    fn column(&self, body_index: usize) -> u32 {
        u32::try_from(body_index + 1).unwrap_or(u32::MAX)
    }

    /// An error about the field starting at `body_index`.
    pub(crate) fn error(
        &self,
        body_index: usize,
        field: &'static str,
        expected: &'static str,
        found: &str,
    ) -> ProtocolError {
        ProtocolError::BadField {
            line_offset: self.line_offset,
            column: self.column(body_index),
            field,
            expected,
            found: excerpt(found),
            seq: self.seq,
        }
    }

    /// Whether a field is left to read.
    pub(crate) fn has_more(&self) -> bool {
        self.next.is_some()
    }

    /// Takes the next field as the line's sequence id for later errors, if it reads as one
    /// (for errors about unknown tags, whose other fields cannot be known).
    pub(crate) fn adopt_peeked_seq(&mut self) {
        self.seq = self.peek_seq();
    }

    /// The next raw field and its start index, or an error naming the missing field.
    pub(crate) fn raw(
        &mut self,
        field: &'static str,
        expected: &'static str,
    ) -> Result<(&'a str, usize), ProtocolError> {
        let Some(start) = self.next else {
            return Err(self.error(self.body.len(), field, expected, ""));
        };
        let rest = &self.body[start..];
        match rest.find(',') {
            Some(j) => {
                self.next = Some(start + j + 1);
                Ok((&rest[..j], start))
            }
            None => {
                self.next = None;
                Ok((rest, start))
            }
        }
    }

    /// The first field (the tag).
    pub(crate) fn tag(&mut self) -> Result<(&'a str, usize), ProtocolError> {
        self.raw("tag", "a message tag")
    }

    /// The next field read as a sequence id without consuming it.
    fn peek_seq(&self) -> Option<Seq> {
        let start = self.next?;
        let rest = &self.body[start..];
        let field = rest.split(',').next()?;
        parse_uint(field, 5).and_then(|v| Seq::try_from(v).ok())
    }

    pub(crate) fn seq(&mut self) -> Result<Seq, ProtocolError> {
        const EXPECTED: &str = "a sequence id from 0 to 65535";
        let (s, at) = self.raw("seq", EXPECTED)?;
        let v = parse_uint(s, 5)
            .and_then(|v| Seq::try_from(v).ok())
            .ok_or_else(|| self.error(at, "seq", EXPECTED, s))?;
        self.seq = Some(v);
        Ok(v)
    }

    /// A sequence id or `-` for none.
    pub(crate) fn opt_seq(&mut self) -> Result<Option<Seq>, ProtocolError> {
        const EXPECTED: &str = "a sequence id from 0 to 65535, or '-'";
        let (s, at) = self.raw("seq", EXPECTED)?;
        if s == "-" {
            return Ok(None);
        }
        let v = parse_uint(s, 5)
            .and_then(|v| Seq::try_from(v).ok())
            .ok_or_else(|| self.error(at, "seq", EXPECTED, s))?;
        self.seq = Some(v);
        Ok(Some(v))
    }

    /// An unsigned integer of at most `max_digits` digits and at most `max`.
    pub(crate) fn uint(
        &mut self,
        field: &'static str,
        max: u64,
        max_digits: usize,
        expected: &'static str,
    ) -> Result<u64, ProtocolError> {
        let (s, at) = self.raw(field, expected)?;
        parse_uint(s, max_digits)
            .filter(|&v| v <= max)
            .ok_or_else(|| self.error(at, field, expected, s))
    }

    pub(crate) fn dec(&mut self, spec: DecSpec) -> Result<f64, ProtocolError> {
        let (s, at) = self.raw(spec.name, spec.expected)?;
        parse_dec(s)
            .filter(|v| (spec.min..=spec.max).contains(v))
            .ok_or_else(|| self.error(at, spec.name, spec.expected, s))
    }

    /// A text field without commas, at most `max_len` bytes.
    pub(crate) fn token(
        &mut self,
        field: &'static str,
        max_len: usize,
        expected: &'static str,
    ) -> Result<String, ProtocolError> {
        let (s, at) = self.raw(field, expected)?;
        if s.len() > max_len {
            return Err(self.error(at, field, expected, s));
        }
        Ok(s.to_owned())
    }

    /// Everything after the previous comma, commas included, at most `max_len` bytes.
    pub(crate) fn rest(
        &mut self,
        field: &'static str,
        max_len: usize,
        expected: &'static str,
    ) -> Result<String, ProtocolError> {
        let Some(start) = self.next else {
            return Err(self.error(self.body.len(), field, expected, ""));
        };
        self.next = None;
        let s = &self.body[start..];
        if s.len() > max_len {
            return Err(self.error(start, field, expected, s));
        }
        Ok(s.to_owned())
    }

    /// Succeeds when every field has been read.
    pub(crate) fn finish(&self) -> Result<(), ProtocolError> {
        match self.next {
            None => Ok(()),
            Some(start) => Err(self.error(
                start.saturating_sub(1),
                "end",
                "the end of the body (no more fields)",
                &self.body[start.saturating_sub(1)..],
            )),
        }
    }
}

/// `[0-9]{1,max_digits}` as a number.
fn parse_uint(s: &str, max_digits: usize) -> Option<u64> {
    if s.is_empty() || s.len() > max_digits || !s.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    s.parse().ok()
}

/// `-?[0-9]{1,7}(\.[0-9]{1,3})?` as a number.
fn parse_dec(s: &str) -> Option<f64> {
    let digits = s.strip_prefix('-').unwrap_or(s);
    let (int, frac) = match digits.split_once('.') {
        Some((i, f)) => (i, Some(f)),
        None => (digits, None),
    };
    let int_ok = (1..=7).contains(&int.len()) && int.bytes().all(|b| b.is_ascii_digit());
    let frac_ok =
        frac.is_none_or(|f| (1..=3).contains(&f.len()) && f.bytes().all(|b| b.is_ascii_digit()));
    if !(int_ok && frac_ok) {
        return None;
    }
    s.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dec_str(x: f64, spec: DecSpec) -> String {
        let mut s = String::new();
        push_dec(&mut s, x, spec);
        s
    }

    #[test]
    fn decimals_are_canonical() {
        assert_eq!(dec_str(20.0, STEP_CM), "20");
        assert_eq!(dec_str(-0.04, STEP_CM), "0");
        assert_eq!(dec_str(-12.25, STEP_CM), "-12.3");
        assert_eq!(dec_str(102.44, RANGE_CM), "102.4");
        assert_eq!(dec_str(5000.0, STEP_CM), "1000");
        assert_eq!(dec_str(f64::NAN, MAX_RANGE_CM), "0.1");
        assert_eq!(dec_str(f64::INFINITY, RANGE_CM), "1000");
        assert_eq!(dec_str(270.0, HEADING_DEG), "-90");
        assert_eq!(dec_str(-190.0, BEARING_DEG), "170");
        assert_eq!(dec_str(-180.0, BEARING_DEG), "180");
        assert_eq!(dec_str(540.0, BEARING_DEG), "180");
        assert_eq!(dec_str(-30.0, BEARING_DEG), "-30");
        assert_eq!(dec_str(f64::NEG_INFINITY, HEADING_DEG), "-180");
    }

    #[test]
    fn decimal_grammar() {
        assert_eq!(parse_dec("12"), Some(12.0));
        assert_eq!(parse_dec("-0.125"), Some(-0.125));
        assert_eq!(parse_dec("1234567"), Some(1_234_567.0));
        for bad in [
            "", "-", ".5", "5.", "1e3", "+1", "12345678", "1.2345", "nan", "inf", "1,2", " 1",
        ] {
            assert_eq!(parse_dec(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn text_is_sanitised() {
        let mut s = String::new();
        push_text(&mut s, "a,b*c$d\né", false, 100);
        assert_eq!(s, "a?b?c?d??");
        let mut s = String::new();
        push_text(&mut s, "a,b", true, 2);
        assert_eq!(s, "a,");
    }

    #[test]
    fn missing_and_extra_fields_are_reported_with_columns() {
        let mut f = Fields::new("STEP,7", 100);
        assert_eq!(f.tag().map(|t| t.0), Ok("STEP"));
        assert_eq!(f.seq(), Ok(7));
        let e = f.dec(STEP_CM);
        assert!(
            matches!(
                e,
                Err(ProtocolError::BadField {
                    line_offset: 100,
                    column: 7,
                    field: "distance_cm",
                    seq: Some(7),
                    ..
                })
            ),
            "{e:?}"
        );
        let mut f = Fields::new("PING,7,9", 0);
        let _ = f.tag();
        let _ = f.seq();
        assert!(matches!(
            f.finish(),
            Err(ProtocolError::BadField {
                column: 7,
                field: "end",
                ..
            })
        ));
    }
}
