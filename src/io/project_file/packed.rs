//! The sample block of a format-2 project file: each (sensor, point) series is one RON struct
//! whose sample columns are packed binary.
//!
//! ```text
//! (sensor: "S1", point: "P01", count: 3, azimuth_rad: "<base64>", elevation_rad: "<base64>",
//!  time_s: "<base64>", crc32: 2864434397)
//! ```
//!
//! A column is its `count` values as IEEE-754 binary64, little-endian, one after the other
//! (`8 · count` bytes), written in standard base64 with padding (RFC 4648 §4, no line breaks).
//! `time_s` is absent (or `""`) when the log had no times. `crc32` is the CRC-32 (IEEE 802.3,
//! as zlib's `crc32`) of the azimuth bytes, then the elevation bytes, then the time bytes.
//! The values are the radians and seconds the project holds, bit for bit, so a project saved
//! and opened again is the same project, and nothing is rounded to decimal.
//!
//! Reading checks, per series: valid base64, a byte length of exactly `8 · count` per column,
//! and the checksum; a failure names the sensor, the point, the column and the place in the
//! file. Values (finite, in range) are checked afterwards with the rest of the project.

use std::borrow::Cow;

use base64::Engine;
use base64::engine::general_purpose::STANDARD;
use std::io::Write;

use serde::{Deserialize, Serialize};

use crate::io::series_stream::{Next, SeriesReceiver};
use crate::model::{SampleColumns, SampleSeries, TdoaColumns, TdoaSeries};

/// One series as it stands in the file; the column strings borrow from the file's text.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PackedSeries<'a> {
    pub sensor: String,
    pub point: String,
    pub count: usize,
    #[serde(borrow)]
    pub azimuth_rad: Cow<'a, str>,
    #[serde(borrow)]
    pub elevation_rad: Cow<'a, str>,
    #[serde(default, borrow, skip_serializing_if = "str::is_empty")]
    pub time_s: Cow<'a, str>,
    pub crc32: u32,
}

/// What is wrong with a packed series: the column (or "checksum") and the detail, plus the
/// byte offset in the column's text where it was found, when known.
#[derive(Debug)]
pub(super) struct PackedError {
    /// The column's field name, or `crc32`.
    pub field: &'static str,
    /// The memory address of the bad character, when the error is in a column's text (the text
    /// borrows from the file's, so the caller can turn it into a line and column).
    pub address: Option<usize>,
    /// What is wrong.
    pub detail: String,
}

/// The little-endian bytes of `values`: the values' own memory on a little-endian machine (no
/// copy), a copy in `scratch` on another.
fn le_bytes<'a>(values: &'a [f64], scratch: &'a mut Vec<u8>) -> &'a [u8] {
    #[cfg(target_endian = "little")]
    {
        let _ = scratch;
        bytemuck::cast_slice(values)
    }
    #[cfg(not(target_endian = "little"))]
    {
        scratch.clear();
        scratch.reserve(values.len() * 8);
        for v in values {
            scratch.extend_from_slice(&v.to_le_bytes());
        }
        scratch
    }
}

/// The packed form of a series (the strings are new).
#[cfg(test)]
pub(super) fn pack(series: &SampleSeries, scratch: &mut Vec<u8>) -> PackedSeries<'static> {
    let mut p = Packer::new(scratch);
    PackedSeries {
        sensor: series.sensor.clone(),
        point: series.point.clone(),
        count: series.len(),
        azimuth_rad: p.column(series.azimuth_rad()),
        elevation_rad: p.column(series.elevation_rad()),
        time_s: p.column(series.time_s()),
        crc32: p.crc(),
    }
}

/// Packs the columns of one series in file order, the CRC-32 running over their bytes.
struct Packer<'s> {
    crc: crc32fast::Hasher,
    scratch: &'s mut Vec<u8>,
}

impl<'s> Packer<'s> {
    fn new(scratch: &'s mut Vec<u8>) -> Self {
        Self {
            crc: crc32fast::Hasher::new(),
            scratch,
        }
    }

    fn column(&mut self, values: &[f64]) -> Cow<'static, str> {
        let bytes = le_bytes(values, self.scratch);
        self.crc.update(bytes);
        // The SIMD encoder writes what `base64`'s STANDARD engine writes (tested below),
        // about 5x faster.
        Cow::Owned(base64_simd::STANDARD.encode_to_string(bytes))
    }

    fn crc(self) -> u32 {
        self.crc.finalize()
    }
}

/// Unpacks the columns of one series of `count` values in file order, then checks the CRC-32
/// over their bytes.
struct Unpacker<'s> {
    crc: crc32fast::Hasher,
    scratch: &'s mut Vec<u8>,
    count: usize,
}

impl<'s> Unpacker<'s> {
    fn new(scratch: &'s mut Vec<u8>, count: usize) -> Self {
        Self {
            crc: crc32fast::Hasher::new(),
            scratch,
            count,
        }
    }

    /// The next column (`optional`: may be empty, for no values).
    fn column(
        &mut self,
        field: &'static str,
        text: &str,
        optional: bool,
    ) -> Result<Vec<f64>, PackedError> {
        unpack_column(
            field,
            text,
            self.count,
            optional,
            self.scratch,
            &mut self.crc,
        )
    }

    /// Checks the file's checksum against the columns read (`what`: the data, in the message).
    fn check(self, expected: u32, what: &str) -> Result<(), PackedError> {
        let sum = self.crc.finalize();
        if sum == expected {
            return Ok(());
        }
        Err(PackedError {
            field: "crc32",
            address: None,
            detail: format!(
                "checksum mismatch (file says {expected}, the data gives {sum}): the {what} was changed or damaged"
            ),
        })
    }
}

/// A column of exactly `count` values in canonical base64, decoded straight into the values
/// by the SIMD decoder (about 3.5x faster than `base64`'s, and as strict: padding required,
/// no stray bits), the CRC-32 updated over its bytes; `None` for anything else.
fn unpack_fast(text: &str, count: usize, crc: &mut crc32fast::Hasher) -> Option<Vec<f64>> {
    let simd = base64_simd::STANDARD;
    if simd.decoded_length(text.as_bytes()).ok()? != count.checked_mul(8)? {
        return None;
    }
    let mut values = vec![0.0f64; count];
    let out: &mut [u8] = bytemuck::cast_slice_mut(&mut values);
    simd.decode(text.as_bytes(), base64_simd::Out::from_slice(out))
        .ok()?;
    crc.update(bytemuck::cast_slice(&values));
    #[cfg(not(target_endian = "little"))]
    for v in &mut values {
        *v = f64::from_bits(u64::from_le(v.to_bits()));
    }
    Some(values)
}

/// Decodes one column of `count` values (or none, for an optional empty column).
fn unpack_column(
    field: &'static str,
    text: &str,
    count: usize,
    optional: bool,
    bytes: &mut Vec<u8>,
    crc: &mut crc32fast::Hasher,
) -> Result<Vec<f64>, PackedError> {
    let err = |offset: usize, detail: String| PackedError {
        field,
        address: Some(text.as_ptr() as usize + offset),
        detail,
    };
    if optional && text.is_empty() {
        return Ok(Vec::new());
    }
    if let Some(values) = unpack_fast(text, count, crc) {
        return Ok(values);
    }
    // The slow path finds what is wrong and where (or reads a form the fast one refused).
    bytes.clear();
    if let Err(e) = STANDARD.decode_vec(text.as_bytes(), bytes) {
        let offset = match e {
            base64::DecodeError::InvalidByte(at, _) => at,
            base64::DecodeError::InvalidLastSymbol(at, _) => at,
            _ => text.len(),
        };
        // The decoder counts bytes; a non-ASCII character in the column must not be split.
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let shown = text
            .get(offset..)
            .and_then(|rest| rest.chars().next())
            .map_or_else(String::new, |c| format!(" ('{}')", c.escape_debug()));
        return Err(err(
            offset,
            format!(
                "not valid base64 at character {}{shown}: {e}",
                text[..offset].chars().count() + 1
            ),
        ));
    }
    if bytes.len() != count * 8 {
        let whole = bytes.len() / 8;
        let detail = if bytes.len().is_multiple_of(8) {
            format!("holds {whole} values, but count says {count} (truncated or extended?)")
        } else {
            format!(
                "holds {} bytes, not a whole number of 8-byte values (count says {count}; truncated?)",
                bytes.len()
            )
        };
        return Err(err(text.len(), detail));
    }
    crc.update(bytes);
    Ok(bytes
        .chunks_exact(8)
        .map(|b| {
            let mut le = [0u8; 8];
            le.copy_from_slice(b);
            f64::from_le_bytes(le)
        })
        .collect())
}

/// Decodes a packed series, checking lengths and the checksum.
pub(super) fn unpack(
    packed: &PackedSeries<'_>,
    scratch: &mut Vec<u8>,
) -> Result<SampleSeries, PackedError> {
    let mut u = Unpacker::new(scratch, packed.count);
    let azimuth_rad = u.column("azimuth_rad", &packed.azimuth_rad, false)?;
    let elevation_rad = u.column("elevation_rad", &packed.elevation_rad, false)?;
    let time_s = u.column("time_s", &packed.time_s, true)?;
    u.check(packed.crc32, "sample data")?;
    Ok(SampleSeries::with_columns(
        packed.sensor.clone(),
        packed.point.clone(),
        SampleColumns {
            azimuth_rad,
            elevation_rad,
            time_s,
        },
    ))
}

/// One TDOA series as it stands in the file: the same packing as [`PackedSeries`], with the
/// CRC-32 over the `tdoa_m` bytes then the `time_s` bytes.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PackedTdoa<'a> {
    pub sensor: String,
    pub reference: String,
    pub point: String,
    pub count: usize,
    #[serde(borrow)]
    pub tdoa_m: Cow<'a, str>,
    #[serde(default, borrow, skip_serializing_if = "str::is_empty")]
    pub time_s: Cow<'a, str>,
    pub crc32: u32,
}

/// The packed form of a TDOA series.
pub(super) fn pack_tdoa(series: &TdoaSeries, scratch: &mut Vec<u8>) -> PackedTdoa<'static> {
    let mut p = Packer::new(scratch);
    PackedTdoa {
        sensor: series.sensor.clone(),
        reference: series.reference.clone(),
        point: series.point.clone(),
        count: series.len(),
        tdoa_m: p.column(series.tdoa_m()),
        time_s: p.column(series.time_s()),
        crc32: p.crc(),
    }
}

/// Decodes a packed TDOA series, checking lengths and the checksum.
pub(super) fn unpack_tdoa(
    packed: &PackedTdoa<'_>,
    scratch: &mut Vec<u8>,
) -> Result<TdoaSeries, PackedError> {
    let mut u = Unpacker::new(scratch, packed.count);
    let tdoa_m = u.column("tdoa_m", &packed.tdoa_m, false)?;
    let time_s = u.column("time_s", &packed.time_s, true)?;
    u.check(packed.crc32, "TDOA data")?;
    Ok(TdoaSeries::with_columns(
        packed.sensor.clone(),
        packed.reference.clone(),
        packed.point.clone(),
        TdoaColumns { tdoa_m, time_s },
    ))
}

/// A project's sample list as the project file has it after `samples: `: `[]`, or `[`, each
/// series' text, and the closing `    ]` (see [`render`]). Series are packed and written one at
/// a time, so a save never holds the file's text in memory. With many series, packing and
/// rendering (binary, CRC, base64, text) run on helper threads, a few series ahead of the
/// writer, series `k` on helper `k % n`; they are written strictly in order, so the text is
/// the same.
///
/// A list can also come from a [`SeriesReceiver`] while the series are still being read (an
/// import writing its project as it reads, [`crate::io::import_site_to_file`]): each series is
/// rendered as it arrives, on the writing thread. An abandoned stream is an error, so the
/// writing stops and what was written is discarded.
pub(super) enum PackedList<'p> {
    /// A project's series.
    Slice(&'p [SampleSeries]),
    /// Series handed over by a reader, in file order.
    Stream(&'p SeriesReceiver),
}

/// Series rendered ahead per helper thread.
const PACK_AHEAD: usize = 8;

/// Below this many series the rendering stays on the writing thread.
pub(super) const PACK_IN_PARALLEL_FROM: usize = 64;

/// Series shorter than this on average stay on the writing thread too: handing each one to a
/// helper costs more than packing it (measured: the 600 000-sample site of 6 000 series of 100
/// samples wrote in 41 ms in parallel, 23 ms on one thread; 10 000 series of 1 000 gain).
const PACK_IN_PARALLEL_FROM_MEAN_SAMPLES: usize = 500;

/// Bytes of rendered series gathered before a write, on the writing thread.
const WRITE_BATCH: usize = 1 << 20;

impl PackedList<'_> {
    /// Writes the list (type docs).
    pub(super) fn write(&self, out: &mut dyn Write) -> std::io::Result<()> {
        match self {
            Self::Slice(all) => write_slice(all, out),
            Self::Stream(from_reader) => {
                let mut scratch = Vec::new();
                let mut text = Vec::new();
                let mut first = true;
                loop {
                    match from_reader.next() {
                        Next::Series(series) => {
                            if first {
                                out.write_all(b"[\n")?;
                                first = false;
                            }
                            render(&series, &mut scratch, &mut text);
                            if text.len() >= WRITE_BATCH {
                                out.write_all(&text)?;
                                text.clear();
                            }
                        }
                        Next::End => {
                            out.write_all(&text)?;
                            // An empty stream is abandoned (`SeriesStream::finish`); `[]` keeps
                            // the text right all the same.
                            return out.write_all(if first { b"[]" } else { b"    ]" });
                        }
                        Next::Abandoned => {
                            return Err(std::io::Error::other(
                                "the streamed samples were abandoned",
                            ));
                        }
                    }
                }
            }
        }
    }
}

/// [`PackedList::write`] of a project's series.
fn write_slice(all: &[SampleSeries], out: &mut dyn Write) -> std::io::Result<()> {
    if all.is_empty() {
        return out.write_all(b"[]");
    }
    out.write_all(b"[\n")?;
    let helpers = std::thread::available_parallelism().map_or(1, |n| n.get().clamp(1, 4));
    let samples: usize = all.iter().map(SampleSeries::len).sum();
    if all.len() < PACK_IN_PARALLEL_FROM
        || samples < PACK_IN_PARALLEL_FROM_MEAN_SAMPLES * all.len()
        || helpers < 2
    {
        let mut scratch = Vec::new();
        let mut text = Vec::new();
        for series in all {
            render(series, &mut scratch, &mut text);
            if text.len() >= WRITE_BATCH {
                out.write_all(&text)?;
                text.clear();
            }
        }
        out.write_all(&text)?;
        return out.write_all(b"    ]");
    }
    std::thread::scope(|scope| {
        let mut rendered = Vec::with_capacity(helpers);
        for first in 0..helpers {
            let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<u8>>(PACK_AHEAD);
            rendered.push(rx);
            scope.spawn(move || {
                let mut scratch = Vec::new();
                for series in all.iter().skip(first).step_by(helpers) {
                    let mut text = Vec::new();
                    render(series, &mut scratch, &mut text);
                    if tx.send(text).is_err() {
                        return;
                    }
                }
            });
        }
        let mut scratch = Vec::new();
        for (k, series) in all.iter().enumerate() {
            // A helper that stopped (it cannot, short of a panic): render here.
            let text = rendered[k % helpers].recv().unwrap_or_else(|_| {
                let mut text = Vec::new();
                render(series, &mut scratch, &mut text);
                text
            });
            out.write_all(&text)?;
        }
        // Dropping the receivers (on an error above too) stops the helpers.
        Ok::<_, std::io::Error>(())
    })?;
    out.write_all(b"    ]")
}

/// Appends one series as it stands in the project file's sample list: the text RON writes
/// for its [`PackedSeries`] there (pretty, 4-space indents, trailing commas, unescaped strings;
/// tested against RON), with the columns base64-encoded straight into `out`.
pub(super) fn render(series: &SampleSeries, scratch: &mut Vec<u8>, out: &mut Vec<u8>) {
    let mut crc = crc32fast::Hasher::new();
    out.extend_from_slice(b"        (\n            sensor: ");
    push_ron_str(out, &series.sensor);
    out.extend_from_slice(b",\n            point: ");
    push_ron_str(out, &series.point);
    out.extend_from_slice(b",\n            count: ");
    out.extend_from_slice(series.len().to_string().as_bytes());
    let columns = [
        ("azimuth_rad", series.azimuth_rad()),
        ("elevation_rad", series.elevation_rad()),
        ("time_s", series.time_s()),
    ];
    for (name, values) in columns {
        // As `PackedSeries`: an empty time column is left out.
        if name == "time_s" && values.is_empty() {
            continue;
        }
        let bytes = le_bytes(values, scratch);
        crc.update(bytes);
        out.extend_from_slice(b",\n            ");
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(b": \"");
        base64_simd::STANDARD.encode_append(bytes, out);
        out.push(b'"');
    }
    out.extend_from_slice(b",\n            crc32: ");
    out.extend_from_slice(crc.finalize().to_string().as_bytes());
    out.extend_from_slice(b",\n        ),\n");
}

/// Appends `text` as RON writes a string without escapes: in quotes, or, when it holds a quote
/// or a backslash, as a raw string with one `#` more than its longest run of them.
fn push_ron_str(out: &mut Vec<u8>, text: &str) {
    if text.contains(['"', '\\']) {
        let mut longest = 0;
        let mut run = 0;
        for c in text.chars() {
            run = if c == '#' { run + 1 } else { 0 };
            longest = longest.max(run);
        }
        let hashes = "#".repeat(longest + 1);
        out.push(b'r');
        out.extend_from_slice(hashes.as_bytes());
        out.push(b'"');
        out.extend_from_slice(text.as_bytes());
        out.push(b'"');
        out.extend_from_slice(hashes.as_bytes());
    } else {
        out.push(b'"');
        out.extend_from_slice(text.as_bytes());
        out.push(b'"');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series() -> SampleSeries {
        let mut s = SampleSeries::new("S1", "P1");
        s.push(0.1, -0.2, Some(1.5));
        s.push(1.0f64.next_up(), -0.0, Some(1.6));
        s
    }

    #[test]
    fn many_series_are_rendered_in_parallel_into_the_same_text() {
        let all: Vec<SampleSeries> = (0..PACK_IN_PARALLEL_FROM * 3 + 5)
            .map(|k| {
                let mut s = SampleSeries::new(format!("S{k}"), "P1");
                for j in 0..PACK_IN_PARALLEL_FROM_MEAN_SAMPLES + k % 7 {
                    let t = (j % 3 != 1 || k % 2 == 0).then_some(j as f64);
                    s.push(k as f64 * 1e-3, j as f64 * -1e-2, t);
                }
                s
            })
            .collect();
        assert!(all.len() >= PACK_IN_PARALLEL_FROM);
        let mut parallel = Vec::new();
        PackedList::Slice(&all).write(&mut parallel).unwrap();
        let mut serial = b"[\n".to_vec();
        let mut scratch = Vec::new();
        for s in &all {
            render(s, &mut scratch, &mut serial);
        }
        serial.extend_from_slice(b"    ]");
        assert!(parallel == serial);
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let s = series();
        let mut scratch = Vec::new();
        let p = pack(&s, &mut scratch);
        assert_eq!(p.count, 2);
        // 16 bytes -> 24 base64 characters.
        assert_eq!(p.azimuth_rad.len(), 24);
        let back = unpack(&p, &mut scratch).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.elevation_rad()[1].to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn the_simd_codec_writes_and_accepts_what_base64_does() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for n in (0..40).chain([1000, 4097]) {
            let values: Vec<f64> = (0..n)
                .map(|_| {
                    state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                    f64::from_bits(state)
                })
                .collect();
            let mut scratch = Vec::new();
            let text = Packer::new(&mut scratch).column(&values);
            let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
            assert_eq!(text, STANDARD.encode(&bytes), "{n} values");
            let mut crc = crc32fast::Hasher::new();
            let back = unpack_fast(&text, n, &mut crc).unwrap();
            assert!(
                back.iter()
                    .zip(&values)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            assert_eq!(crc.finalize(), crc32fast::hash(&bytes));
            // Wrong counts and damaged text are left to the exact decoder.
            assert!(unpack_fast(&text, n + 1, &mut crc32fast::Hasher::new()).is_none());
            if !text.is_empty() {
                let cut = &text[..text.len() - 4];
                assert!(unpack_fast(cut, n, &mut crc32fast::Hasher::new()).is_none());
                let mut bad = text.to_string();
                bad.replace_range(1..2, "*");
                assert!(unpack_fast(&bad, n, &mut crc32fast::Hasher::new()).is_none());
            }
        }
        // Non-canonical trailing bits: both decoders refuse them ("AB==" is canonical "AA==").
        for text in ["AB==", "AAB=", "AAAAAB=="] {
            assert!(STANDARD.decode(text).is_err(), "{text}");
            assert!(base64_simd::STANDARD.decode_to_vec(text).is_err(), "{text}");
        }
    }

    #[test]
    fn a_non_ascii_character_in_a_column_is_an_error_not_a_panic() {
        let mut packed = pack(&series(), &mut Vec::new());
        let mut text = packed.azimuth_rad.to_string();
        text.replace_range(3..4, "\u{fffd}");
        packed.azimuth_rad = std::borrow::Cow::Owned(text);
        let e = unpack(&packed, &mut Vec::new()).unwrap_err();
        assert_eq!(e.field, "azimuth_rad");
        assert!(
            e.detail.contains("not valid base64 at character 4"),
            "{}",
            e.detail
        );
    }

    #[test]
    fn damage_is_found() {
        let s = series();
        let mut scratch = Vec::new();
        let good = pack(&s, &mut scratch);
        // A changed character that is still valid base64: the checksum catches it.
        let mut p = pack(&s, &mut scratch);
        let mut t = good.azimuth_rad.to_string();
        t.replace_range(3..4, if &t[3..4] == "A" { "B" } else { "A" });
        p.azimuth_rad = Cow::Owned(t);
        let e = unpack(&p, &mut scratch).unwrap_err();
        assert_eq!(e.field, "crc32");
        // A character outside the alphabet.
        let mut p = pack(&s, &mut scratch);
        p.elevation_rad = Cow::Owned(format!("AB*{}", &good.elevation_rad[3..]));
        let e = unpack(&p, &mut scratch).unwrap_err();
        assert_eq!(e.field, "elevation_rad");
        assert_eq!(e.address, Some(p.elevation_rad.as_ptr() as usize + 2));
        assert!(e.detail.contains("character 3 ('*')"), "{}", e.detail);
        // Truncated by a whole value / by a few bytes.
        let mut p = pack(&s, &mut scratch);
        p.count = 3;
        let e = unpack(&p, &mut scratch).unwrap_err();
        assert!(
            e.detail.contains("holds 2 values, but count says 3"),
            "{}",
            e.detail
        );
        let mut p = pack(&s, &mut scratch);
        p.time_s = Cow::Owned(STANDARD.encode([0u8; 12]));
        let e = unpack(&p, &mut scratch).unwrap_err();
        assert_eq!(e.field, "time_s");
        assert!(e.detail.contains("12 bytes"), "{}", e.detail);
    }
}
