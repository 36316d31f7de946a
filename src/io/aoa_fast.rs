//! The parallel fast path of `aoa.csv` for clean files, with the exact reader
//! ([`super::aoa::read_aoa_stream`]) as the fallback.
//!
//! How it works: the header is read by the streaming CSV reader (same record, same warnings,
//! same [`super::aoa::layout`]). The bytes after it are cut into blocks (a few megabytes, each
//! ending just after a line feed) by a reader thread and handed round-robin to worker threads
//! through bounded channels; each worker splits its block into lines and fields, looks the ids
//! up (the previous line's pair is tried first) and parses the numbers with the same checks as
//! the exact reader, giving runs of samples per (sensor, point). The calling thread takes the
//! workers' results strictly in block order and appends the runs to the series in order of
//! first appearance, exactly as [`SampleSeries::push`] would sample by sample (times are kept
//! only while every sample of the series has one). At most two blocks per worker are in flight,
//! so memory stays bounded. Given a [`SeriesStream`] ([`Options::stream`]), the merge also
//! hands each series over, in order, once a whole block has passed without a sample of it, so
//! that a writer can write the project file while the rest is read (the hand-off is a guess
//! that the stream checks; see [`super::series_stream`]).
//!
//! The strict line parser ([`parse_block_strict`]) reads the common layout without splitting
//! lines into fields first; where the two ids lead the line, a line that starts with the
//! previous line's ids (through the comma after them) has the same pair, which one comparison
//! tells.
//!
//! Why results are identical: the fast path handles only what it can handle exactly — files
//! with a `point` column whose data lines hold no `"`, no CR except the one of a CRLF, no
//! comment, only valid UTF-8, exactly the header's number of fields, known ids and numbers the
//! exact reader accepts. On such lines the CSV rules reduce to "split at commas, trim spaces
//! and tabs at the start and whitespace at the end, skip blank lines", which is what is done
//! here. Anything else anywhere in the file (an anomaly: also a read error, a worker that
//! stopped, a file with no data row) abandons the fast path, and the caller reads the whole
//! file again with the exact reader, which gives the result, the warnings and the error text.
//! Only cancellation ends the fast path with an error ([`IoError::Cancelled`], checked per
//! block).

use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::Path;
use std::sync::Mutex;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

use crate::model::{SampleSeries, Sensor, SurveyPoint};

use super::aoa::{KNOWN_COLUMNS, Layout, index_of, layout};
use super::csv::{CsvTable, open};
// Numbers written plainly, straight from the bytes: the same `f64`, bit for bit, as the exact
// reader's `str::parse` of the whole field (tested below).
use super::decimal::parse_plain;
use super::series_stream::SeriesStream;
use super::{IoError, Progress, Visit, Warning};

/// The default block size (bytes).
pub(crate) const BLOCK_SIZE: usize = 8 << 20;

/// How much of the file start may hold the lines up to the header.
const HEAD_LIMIT: u64 = 1 << 20;

/// How the fast path runs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Options<'s> {
    /// Bytes per block (a block is longer when a line is).
    pub block_size: usize,
    /// Worker threads (at least one).
    pub workers: usize,
    /// Try the strict line parser first ([`parse_block_strict`]); off only to measure or test
    /// the general parser alone.
    pub strict: bool,
    /// Where complete-looking series are handed over while the file is still being read
    /// (module docs of [`super::series_stream`]): a series is handed over once a whole block
    /// passed without a sample of it.
    pub stream: Option<&'s SeriesStream>,
}

impl Default for Options<'_> {
    fn default() -> Self {
        Self {
            block_size: BLOCK_SIZE,
            workers: std::thread::available_parallelism().map_or(1, |n| n.get().clamp(1, 8)),
            strict: true,
            stream: None,
        }
    }
}

/// What the fast path gave: `None` when it gave up (the exact reader must read the file).
pub(crate) type FastResult = Result<Option<(Vec<SampleSeries>, Vec<Warning>)>, IoError>;

/// The columns and ids a worker needs.
struct Context<'a> {
    columns: usize,
    sensor: usize,
    point: usize,
    az: usize,
    el: usize,
    time: Option<usize>,
    radians: bool,
    sensor_index: HashMap<&'a str, usize>,
    point_index: HashMap<&'a str, usize>,
    /// What each column is, when every column is one of the five the strict line parser
    /// reads ([`parse_block_strict`]); `None` when the file has other columns or
    /// [`Options::strict`] is off.
    kinds: Option<Vec<Kind>>,
}

/// A column the strict line parser reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Sensor,
    Point,
    Azimuth,
    Elevation,
    Time,
}

/// The kinds of the `columns` columns, if each is one of the five.
fn kinds_of(
    columns: usize,
    sensor: usize,
    point: usize,
    az: usize,
    el: usize,
    time: Option<usize>,
) -> Option<Vec<Kind>> {
    (0..columns)
        .map(|i| match i {
            _ if i == sensor => Some(Kind::Sensor),
            _ if i == point => Some(Kind::Point),
            _ if i == az => Some(Kind::Azimuth),
            _ if i == el => Some(Kind::Elevation),
            _ if Some(i) == time => Some(Kind::Time),
            _ => None,
        })
        .collect()
}

/// A block of whole lines and the file offset just after it.
struct Block {
    bytes: Vec<u8>,
    end: u64,
}

/// Consecutive samples of one (sensor, point) in a block.
struct Run {
    sensor: usize,
    point: usize,
    len: usize,
    /// Every sample of the run has a time.
    timed: bool,
}

/// The samples of one block, in file order.
struct Parsed {
    runs: Vec<Run>,
    az: Vec<f64>,
    el: Vec<f64>,
    /// Times (NaN for none), only with a time column.
    time: Vec<f64>,
    end: u64,
}

/// A worker's answer for one block: `None` for an anomaly.
type Answer = Option<Parsed>;

/// The fast path of [`super::read_aoa_with`]; `Ok(None)` when the file is not clean (or
/// anything went wrong) and the exact reader must read it.
pub(crate) fn read_aoa_fast(
    path: &Path,
    sensors: &[Sensor],
    points: &[SurveyPoint],
    visits: Option<&[Visit]>,
    progress: &Progress,
    options: Options<'_>,
) -> FastResult {
    // The header, as the exact reader reads it.
    let Ok(mut stream) = open(path, Some(progress)) else {
        return Ok(None);
    };
    let header = match stream.next_row() {
        Ok(Some(row)) => row.owned(),
        Ok(None) => return Ok(None),
        Err(e @ IoError::Cancelled { .. }) => return Err(e),
        Err(_) => return Ok(None),
    };
    drop(stream);
    let columns = header.fields.len();
    let header_line = header.line;
    let table = CsvTable {
        file: path.to_path_buf(),
        header,
        rows: Vec::new(),
    };
    let mut warnings = table.unknown_columns(KNOWN_COLUMNS);
    let Ok(l) = layout(&table, visits, &mut warnings) else {
        return Ok(None);
    };
    let Layout {
        sensor,
        az,
        el,
        radians,
        point: Some(point),
        time,
        ..
    } = l
    else {
        return Ok(None);
    };
    let Ok(mut file) = File::open(path) else {
        return Ok(None);
    };
    let mut head = Vec::new();
    if (&mut file).take(HEAD_LIMIT).read_to_end(&mut head).is_err() {
        return Ok(None);
    }
    let Some(data_start) = data_start(&head, header_line) else {
        return Ok(None);
    };
    let carry = head.split_off(data_start);
    let context = Context {
        columns,
        sensor,
        point,
        az,
        el,
        time,
        radians,
        sensor_index: index_of(sensors.iter().map(|s| s.id.as_str())),
        point_index: index_of(points.iter().map(|p| p.id.as_str())),
        kinds: options
            .strict
            .then(|| kinds_of(columns, sensor, point, az, el, time))
            .flatten(),
    };
    let merged = run(
        file,
        carry,
        data_start as u64,
        &context,
        sensors,
        points,
        progress,
        options,
    );
    if !matches!(merged, Merged::Done(_))
        && let Some(stream) = options.stream
    {
        // What was handed over will not be the result: the writer can stop now.
        stream.abandon();
    }
    match merged {
        Merged::Done(series) => Ok(Some((series, warnings))),
        Merged::GaveUp => Ok(None),
        Merged::Cancelled => Err(IoError::Cancelled {
            file: path.to_path_buf(),
        }),
    }
}

/// The offset of the first byte after the header (on line `header_line`), if every line up
/// to it is plain (no quote, no lone CR) so that lines are counted by line feeds.
fn data_start(head: &[u8], header_line: usize) -> Option<usize> {
    let start = if head.starts_with(b"\xef\xbb\xbf") {
        3
    } else {
        0
    };
    let end = memchr::memchr_iter(b'\n', &head[start..])
        .nth(header_line.checked_sub(1)?)
        .map(|k| start + k + 1)?;
    let prefix = &head[start..end];
    let lone_cr = memchr::memchr_iter(b'\r', prefix).any(|k| prefix.get(k + 1) != Some(&b'\n'));
    (memchr::memchr(b'"', prefix).is_none() && !lone_cr).then_some(end)
}

/// Spare buffers handed back for reuse, so that blocks do not fault in fresh pages.
struct Pool<T>(Mutex<Vec<T>>);

impl<T> Default for Pool<T> {
    fn default() -> Self {
        Self(Mutex::new(Vec::new()))
    }
}

impl<T> Pool<T> {
    /// A spare, if any.
    fn take(&self) -> Option<T> {
        self.0.lock().ok()?.pop()
    }

    /// Keeps `spare` for reuse (a few at most).
    fn give(&self, spare: T) {
        if let Ok(mut v) = self.0.lock()
            && v.len() < 8
        {
            v.push(spare);
        }
    }
}

/// The spare blocks and parsed columns.
#[derive(Default)]
struct Pools {
    bytes: Pool<Vec<u8>>,
    parsed: Pool<Parsed>,
}

/// How the merge ended.
enum Merged {
    Done(Vec<SampleSeries>),
    GaveUp,
    Cancelled,
}

/// Reads the blocks (a thread), parses them (`options.workers` threads) and merges them in
/// order (this thread).
#[allow(clippy::too_many_arguments)]
fn run(
    file: File,
    carry: Vec<u8>,
    start: u64,
    context: &Context<'_>,
    sensors: &[Sensor],
    points: &[SurveyPoint],
    progress: &Progress,
    options: Options<'_>,
) -> Merged {
    let workers = options.workers.max(1);
    let block_size = options.block_size.max(1);
    let pools = &Pools::default();
    std::thread::scope(|scope| {
        let mut job_senders = Vec::with_capacity(workers);
        let mut answers = Vec::with_capacity(workers);
        let mut handles = Vec::with_capacity(workers);
        for _ in 0..workers {
            let (job_tx, job_rx) = sync_channel::<Block>(1);
            let (answer_tx, answer_rx) = sync_channel::<Answer>(1);
            job_senders.push(job_tx);
            answers.push(answer_rx);
            handles.push(scope.spawn(move || work(&job_rx, &answer_tx, context, pools)));
        }
        let reader = scope
            .spawn(move || read_blocks(file, carry, start, block_size, &job_senders, &pools.bytes));
        let merged = merge(
            &answers,
            sensors,
            points,
            context.time.is_some(),
            progress,
            pools,
            options.stream,
        );
        // Stops the workers and the reader if the merge ended early.
        drop(answers);
        let workers_ok = handles.into_iter().all(|h| h.join().is_ok());
        let sent = reader.join().ok().flatten();
        match merged {
            MergeEnd::Done(series, blocks) if workers_ok && sent == Some(blocks) => {
                Merged::Done(series)
            }
            MergeEnd::Done(..) | MergeEnd::GaveUp => Merged::GaveUp,
            MergeEnd::Cancelled => Merged::Cancelled,
        }
    })
}

/// The reader thread: blocks of whole lines, round-robin to the workers. The number of blocks
/// sent, or `None` when reading failed or a worker stopped.
fn read_blocks(
    mut file: File,
    mut carry: Vec<u8>,
    mut offset: u64,
    block_size: usize,
    workers: &[SyncSender<Block>],
    spare: &Pool<Vec<u8>>,
) -> Option<usize> {
    let mut sent = 0usize;
    // What was read with the header may hold many blocks' worth (with small blocks): whole
    // lines of it go first, a block at a time.
    let mut start = 0;
    while carry.len() - start > block_size {
        let Some(k) = memchr::memrchr(b'\n', &carry[start..start + block_size]) else {
            // A line longer than a block: the loop below reads on.
            break;
        };
        let bytes = carry[start..start + k + 1].to_vec();
        start += k + 1;
        offset += bytes.len() as u64;
        workers[sent % workers.len()]
            .send(Block { bytes, end: offset })
            .ok()?;
        sent += 1;
    }
    carry.drain(..start);
    loop {
        // A spare block keeps its bytes: growing it zeroes only what it lacks, and the read
        // overwrites the rest (read_to_end would zero the whole block again each time).
        let mut bytes = spare.take().unwrap_or_default();
        let want = if carry.len() < block_size {
            block_size
        } else {
            carry.len() + block_size
        };
        bytes.resize(want, 0);
        bytes[..carry.len()].copy_from_slice(&carry);
        let mut filled = carry.len();
        while filled < want {
            match file.read(&mut bytes[filled..]) {
                Ok(0) => break,
                Ok(k) => filled += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(_) => return None,
            }
        }
        bytes.truncate(filled);
        let at_end = filled < want;
        let cut = if at_end {
            bytes.len()
        } else {
            match memchr::memrchr(b'\n', &bytes) {
                Some(k) => k + 1,
                None => {
                    // A line longer than a block: read on.
                    carry = bytes;
                    continue;
                }
            }
        };
        carry = bytes[cut..].to_vec();
        bytes.truncate(cut);
        offset += cut as u64;
        if !bytes.is_empty() {
            workers[sent % workers.len()]
                .send(Block { bytes, end: offset })
                .ok()?;
            sent += 1;
        }
        if at_end {
            return Some(sent);
        }
    }
}

/// A worker thread: parses blocks until there are no more or nobody listens.
fn work(
    jobs: &Receiver<Block>,
    answers: &SyncSender<Answer>,
    context: &Context<'_>,
    pools: &Pools,
) {
    for block in jobs {
        let answer = match parse_block_strict(&block.bytes, context, pools.parsed.take()) {
            Ok(parsed) => Some(parsed),
            Err(spare) => parse_block(&block.bytes, context, spare),
        }
        .map(|mut p| {
            p.end = block.end;
            p
        });
        pools.bytes.give(block.bytes);
        let anomaly = answer.is_none();
        if answers.send(answer).is_err() || anomaly {
            return;
        }
    }
}

/// The ranges a valid azimuth and elevation lie in, in the file's unit.
fn ranges(radians: bool) -> (f64, f64) {
    if radians {
        (std::f64::consts::PI, std::f64::consts::FRAC_PI_2)
    } else {
        (180.0, 90.0)
    }
}

impl Parsed {
    /// `spare` emptied, or new columns sized for a block of `bytes` bytes.
    fn reuse(spare: Option<Parsed>, bytes: usize, has_time: bool) -> Parsed {
        let guess = bytes / 48 + 1;
        let mut p = spare.unwrap_or_else(|| Parsed {
            runs: Vec::new(),
            az: Vec::with_capacity(guess),
            el: Vec::with_capacity(guess),
            time: Vec::with_capacity(if has_time { guess } else { 0 }),
            end: 0,
        });
        p.runs.clear();
        p.az.clear();
        p.el.clear();
        p.time.clear();
        p
    }

    /// [`Parsed::push`] of an untimed sample of the pair of the line before (so of the last
    /// run, when there is one), without the time column's work.
    #[inline]
    fn push_to_last_run(&mut self, sensor: usize, point: usize, az: f64, el: f64, c: &Context<'_>) {
        match self.runs.last_mut() {
            Some(r) if c.time.is_none() && r.sensor == sensor && r.point == point => {
                r.len += 1;
                r.timed = false;
                let (az, el) = if c.radians {
                    (az, el)
                } else {
                    (az.to_radians(), el.to_radians())
                };
                self.az.push(az);
                self.el.push(el);
            }
            _ => self.push(sensor, point, az, el, None, c),
        }
    }

    /// Appends a sample of `(sensor, point)` (angles in the file's unit), extending the last
    /// run when it is the same pair.
    #[inline]
    fn push(
        &mut self,
        sensor: usize,
        point: usize,
        az: f64,
        el: f64,
        time: Option<f64>,
        c: &Context<'_>,
    ) {
        let (az, el) = if c.radians {
            (az, el)
        } else {
            (az.to_radians(), el.to_radians())
        };
        match self.runs.last_mut() {
            Some(r) if r.sensor == sensor && r.point == point => {
                r.len += 1;
                r.timed &= time.is_some();
            }
            _ => self.runs.push(Run {
                sensor,
                point,
                len: 1,
                timed: time.is_some(),
            }),
        }
        self.az.push(az);
        self.el.push(el);
        if c.time.is_some() {
            self.time.push(time.unwrap_or(f64::NAN));
        }
    }
}

/// Where the next field starts after a field that ends at `i`: past its comma (a field before
/// the last), or past the LF or CRLF that ends the line (the last field; the block's end is a
/// line's end too). `None` when something else follows.
fn after_field(bytes: &[u8], i: usize, last: bool) -> Option<usize> {
    match (bytes.get(i), last) {
        (Some(b','), false) | (Some(b'\n'), true) => Some(i + 1),
        (Some(b'\r'), true) if matches!(bytes.get(i + 1), Some(b'\n') | None) => Some(i + 2),
        (None, true) => Some(i),
        _ => None,
    }
}

/// An id field's text for the lookup, as the exact reader sees it: `None` when it holds a
/// quote or a CR (the general parser decides those) or is not UTF-8.
fn plain_id(raw: &[u8]) -> Option<&str> {
    if memchr::memchr2(b'"', b'\r', raw).is_some() {
        return None;
    }
    std::str::from_utf8(raw).ok().map(trimmed)
}

/// The strict line parser, for files whose every column is the sensor, the point, an angle or
/// the time. A line must be its fields separated by single commas and end in LF or CRLF (or
/// the block's end): ids without quote or CR, numbers with no space around them, a time that is
/// a number or empty; a line may not start with a space, tab or `#`; empty lines are skipped.
/// Numbers are parsed straight from the bytes, which spares splitting the line first. On such
/// lines the CSV rules give exactly these fields, so the samples are the general parser's.
/// `Err(spare)` at the first line of any other form (a valid one, or an anomaly): the general
/// parser ([`parse_block`]) then reads the block.
fn parse_block_strict(
    bytes: &[u8],
    c: &Context<'_>,
    spare: Option<Parsed>,
) -> Result<Parsed, Option<Parsed>> {
    let Some(kinds) = c.kinds.as_deref() else {
        return Err(spare);
    };
    let mut p = Parsed::reuse(spare, bytes.len(), c.time.is_some());
    let (az_range, el_range) = ranges(c.radians);
    let last_column = kinds.len().saturating_sub(1);
    let n = bytes.len();
    let mut i = 0usize;
    // The previous line's raw id fields and what they are.
    let mut last: Option<(&[u8], &[u8], usize, usize)> = None;
    // When the two ids lead the line (then only numbers), the previous line's start through
    // the comma after its ids: a line that starts so has the same ids (a comma ends an id),
    // which one comparison tells instead of reading the ids again.
    let ids_lead = kinds.len() > 2
        && matches!(
            kinds[..2],
            [Kind::Sensor, Kind::Point] | [Kind::Point, Kind::Sensor]
        );
    let mut lead: &[u8] = &[];
    // The commonest layout of all: the ids, then azimuth and elevation.
    let ids_then_angles = ids_lead && kinds[2..] == [Kind::Azimuth, Kind::Elevation];
    while i < n {
        match bytes[i] {
            b'\n' => {
                i += 1;
                continue;
            }
            b'\r' if bytes.get(i + 1) == Some(&b'\n') => {
                i += 2;
                continue;
            }
            b' ' | b'\t' | b'#' => return Err(Some(p)),
            _ => {}
        }
        let line_start = i;
        let same_lead = !lead.is_empty() && starts_with(&bytes[i..], lead);
        if same_lead
            && ids_then_angles
            && let Some((sensor, point)) = last.map(|(_, _, s, pt)| (s, pt))
        {
            // The same pair as the line before, then two numbers: what the loop below does for
            // this line, without going through the columns.
            let angles = parse_plain(bytes, i + lead.len())
                .filter(|(az, end)| az.is_finite() && bytes.get(*end) == Some(&b','))
                .and_then(|(az, end)| {
                    let (el, end) = parse_plain(bytes, end + 1)?;
                    let next = after_field(bytes, end, true)?;
                    el.is_finite().then_some((az, el, next))
                });
            match angles {
                Some((az, el, next))
                    if (-az_range..=az_range).contains(&az)
                        && (-el_range..=el_range).contains(&el) =>
                {
                    p.push_to_last_run(sensor, point, az, el, c);
                    i = next;
                    continue;
                }
                _ => return Err(Some(p)),
            }
        }
        let first_column = if same_lead {
            i += lead.len();
            2
        } else {
            0
        };
        let mut ids_end = i;
        let (mut sensor_raw, mut point_raw): (&[u8], &[u8]) = (&[], &[]);
        let (mut az, mut el, mut time) = (f64::NAN, f64::NAN, None);
        for (column, &kind) in kinds.iter().enumerate().skip(first_column) {
            let end_of_line = column == last_column;
            let next = match kind {
                Kind::Sensor | Kind::Point => {
                    let rest = &bytes[i.min(n)..];
                    // Ids are short: a plain loop beats a vectorised search here.
                    let len = rest
                        .iter()
                        .position(|&b| b == b',' || b == b'\n')
                        .unwrap_or(rest.len());
                    let mut raw = &rest[..len];
                    if end_of_line && let Some(r) = raw.strip_suffix(b"\r") {
                        raw = r;
                    }
                    if kind == Kind::Sensor {
                        sensor_raw = raw;
                    } else {
                        point_raw = raw;
                    }
                    after_field(bytes, i + len, end_of_line)
                }
                Kind::Time if after_field(bytes, i, end_of_line).is_some() => {
                    // An empty time.
                    after_field(bytes, i, end_of_line)
                }
                Kind::Azimuth | Kind::Elevation | Kind::Time => match parse_plain(bytes, i) {
                    Some((v, end)) if v.is_finite() => {
                        match kind {
                            Kind::Azimuth => az = v,
                            Kind::Elevation => el = v,
                            _ => time = Some(v),
                        }
                        after_field(bytes, end, end_of_line)
                    }
                    _ => None,
                },
            };
            match next {
                Some(k) => i = k,
                None => return Err(Some(p)),
            }
            if column == 1 {
                ids_end = i;
            }
        }
        if !(-az_range..=az_range).contains(&az) || !(-el_range..=el_range).contains(&el) {
            return Err(Some(p));
        }
        let (sensor, point) = match last {
            Some((_, _, s, pt)) if same_lead => (s, pt),
            Some((s_raw, p_raw, s, pt)) if same(s_raw, sensor_raw) && same(p_raw, point_raw) => {
                if ids_lead {
                    lead = &bytes[line_start..ids_end];
                }
                (s, pt)
            }
            _ => {
                let ids = plain_id(sensor_raw)
                    .and_then(|s| c.sensor_index.get(s))
                    .zip(plain_id(point_raw).and_then(|pt| c.point_index.get(pt)));
                let Some((&s, &pt)) = ids else {
                    return Err(Some(p));
                };
                last = Some((sensor_raw, point_raw, s, pt));
                if ids_lead {
                    lead = &bytes[line_start..ids_end];
                }
                (s, pt)
            }
        };
        p.push(sensor, point, az, el, time, c);
    }
    Ok(p)
}

/// The text of a field as the exact reader sees it ([`super::csv::Row::text`]).
fn trimmed(raw: &str) -> &str {
    raw.trim_start_matches([' ', '\t']).trim_end()
}

/// A field with spaces and tabs trimmed at the start and ASCII whitespace at the end, as the
/// exact reader trims: where it parses as a number, it is the exact reader's text (a number
/// ends with no whitespace), and where not, the line is an anomaly anyway.
fn trimmed_ascii(raw: &str) -> &str {
    let b = raw.as_bytes();
    match (b.first(), b.last()) {
        (Some(x), Some(z)) if !matches!(x, b' ' | b'\t') && !matches!(z, b' ' | b'\t'..=b'\r') => {
            raw
        }
        _ => raw
            .trim_start_matches([' ', '\t'])
            .trim_end_matches([' ', '\t', '\n', '\x0b', '\x0c', '\r']),
    }
}

/// A number the exact reader accepts (not empty, finite), if it is one.
fn number(raw: &str) -> Option<f64> {
    let text = trimmed_ascii(raw);
    if text.is_empty() {
        return None;
    }
    text.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// A number within `[-range, range]`, if it is one.
fn number_in(raw: &str, range: f64) -> Option<f64> {
    number(raw).filter(|&v| !(v < -range || v > range))
}

/// `bytes.starts_with(lead)` for a short `lead` (a line's ids), eight bytes at a time and
/// without a call.
#[inline]
fn starts_with(bytes: &[u8], lead: &[u8]) -> bool {
    let Some(head) = bytes.get(..lead.len()) else {
        return false;
    };
    let word_at = |b: &[u8], at: usize| {
        b.get(at..at + 8)
            .and_then(|w| <[u8; 8]>::try_from(w).ok())
            .map(u64::from_ne_bytes)
    };
    if (8..=16).contains(&lead.len()) {
        // Two words, overlapping in the middle: the first eight bytes and the last eight.
        let tail = lead.len() - 8;
        return word_at(head, 0) == word_at(lead, 0) && word_at(head, tail) == word_at(lead, tail);
    }
    let word = |b: &[u8]| {
        let mut w = [0u8; 8];
        w[..b.len()].copy_from_slice(b);
        u64::from_ne_bytes(w)
    };
    let mut a = head.chunks(8);
    let mut b = lead.chunks(8);
    loop {
        match (a.next(), b.next()) {
            (Some(x), Some(y)) if word(x) == word(y) => {}
            (None, None) => return true,
            _ => return false,
        }
    }
}

/// Byte equality for short slices (ids), without a call.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y)
}

/// The samples of a block of whole lines, or `None` at the first anomaly.
fn parse_block(bytes: &[u8], c: &Context<'_>, spare: Option<Parsed>) -> Option<Parsed> {
    // No quote, and a CR only before a line feed (or at the very end: the file's last line).
    let n = bytes.len();
    if memchr::memchr2_iter(b'"', b'\r', bytes)
        .any(|k| bytes[k] == b'"' || (k + 1 < n && bytes[k + 1] != b'\n'))
    {
        return None;
    }
    let text = std::str::from_utf8(bytes).ok()?;
    let mut p = Parsed::reuse(spare, n, c.time.is_some());
    let (az_range, el_range) = ranges(c.radians);
    // Field ranges of the current line.
    let mut fields: Vec<(usize, usize)> = Vec::with_capacity(c.columns + 1);
    // The previous line's raw id fields and what they are.
    let mut last: Option<(&[u8], &[u8], usize, usize)> = None;
    let (mut line_start, mut field_start) = (0usize, 0usize);
    for k in memchr::memchr2_iter(b',', b'\n', bytes).chain(std::iter::once(n)) {
        fields.push((field_start, k));
        field_start = k + 1;
        if k < n && bytes[k] == b',' {
            continue;
        }
        let start = line_start;
        line_start = k + 1;
        // The line is `start..k`; without the CR of a CRLF.
        let mut end = k;
        if end > start && bytes[end - 1] == b'\r' {
            end -= 1;
            if let Some(f) = fields.last_mut() {
                f.1 = end;
            }
        }
        match bytes[start..end].iter().find(|&&b| b != b' ' && b != b'\t') {
            None => {
                fields.clear();
                continue;
            }
            Some(b'#') => return None,
            Some(_) => {}
        }
        if fields.len() != c.columns {
            return None;
        }
        let field = |i: usize| &text[fields[i].0..fields[i].1];
        let (sensor_raw, point_raw) = (field(c.sensor).as_bytes(), field(c.point).as_bytes());
        let (sensor, point) = match last {
            Some((s_raw, p_raw, s, pt)) if same(s_raw, sensor_raw) && same(p_raw, point_raw) => {
                (s, pt)
            }
            _ => {
                let s = *c.sensor_index.get(trimmed(field(c.sensor)))?;
                let pt = *c.point_index.get(trimmed(field(c.point)))?;
                last = Some((sensor_raw, point_raw, s, pt));
                (s, pt)
            }
        };
        let az = number_in(field(c.az), az_range)?;
        let el = number_in(field(c.el), el_range)?;
        let time = match c.time {
            Some(i) => {
                if trimmed_ascii(field(i)).is_empty() {
                    // Blank in ASCII: the exact reader's text is empty too.
                    None
                } else {
                    Some(number(field(i))?)
                }
            }
            None => None,
        };
        fields.clear();
        p.push(sensor, point, az, el, time, c);
    }
    Some(p)
}

/// How the merge of the answers ended: the series and the number of blocks merged.
enum MergeEnd {
    Done(Vec<SampleSeries>, usize),
    GaveUp,
    Cancelled,
}

/// Takes the answers in block order (block `k` from worker `k % n`) into the series.
fn merge(
    answers: &[Receiver<Answer>],
    sensors: &[Sensor],
    points: &[SurveyPoint],
    has_time: bool,
    progress: &Progress,
    pools: &Pools,
    mut stream: Option<&SeriesStream>,
) -> MergeEnd {
    let mut series: Vec<SampleSeries> = Vec::new();
    // The last block each series had samples in, and how many were handed to `stream`.
    let mut last_block: Vec<usize> = Vec::new();
    let mut handed = 0usize;
    let mut series_of: HashMap<(usize, usize), usize> = HashMap::new();
    let mut last: Option<(usize, usize, usize)> = None;
    let mut samples = 0usize;
    let mut blocks = 0usize;
    while let Ok(answer) = answers[blocks % answers.len()].recv() {
        let Some(p) = answer else {
            return MergeEnd::GaveUp;
        };
        blocks += 1;
        let mut at = 0;
        for run in &p.runs {
            let index = match last {
                Some((s, pt, i)) if s == run.sensor && pt == run.point => i,
                _ => *series_of.entry((run.sensor, run.point)).or_insert_with(|| {
                    series.push(SampleSeries::new(
                        sensors[run.sensor].id.clone(),
                        points[run.point].id.clone(),
                    ));
                    last_block.push(0);
                    series.len() - 1
                }),
            };
            last = Some((run.sensor, run.point, index));
            last_block[index] = blocks;
            if index < handed
                && let Some(s) = stream.take()
            {
                // A series handed over grows: the file is not grouped as guessed.
                s.abandon();
            }
            let c = series[index].columns_mut();
            let range = at..at + run.len;
            // As `SampleSeries::push` sample by sample: times only while all have one.
            if has_time && run.timed && c.time_s.len() == c.azimuth_rad.len() {
                c.time_s.extend_from_slice(&p.time[range.clone()]);
            } else {
                c.time_s.clear();
            }
            c.azimuth_rad.extend_from_slice(&p.az[range.clone()]);
            c.elevation_rad.extend_from_slice(&p.el[range]);
            at += run.len;
        }
        samples += p.az.len();
        if let Some(s) = stream {
            // Series with no sample in this whole block (blocks are counted from 1).
            let from = handed;
            while handed < series.len() && last_block[handed] < blocks {
                handed += 1;
            }
            s.hand(&series[from..handed]);
        }
        progress.set_done(p.end);
        pools.parsed.give(p);
        if progress.is_cancelled() {
            return MergeEnd::Cancelled;
        }
    }
    if samples == 0 {
        return MergeEnd::GaveUp;
    }
    MergeEnd::Done(series, blocks)
}

#[cfg(test)]
mod tests {
    use super::{Context, Kind, kinds_of, parse_block_strict, parse_plain};
    use std::collections::HashMap;

    /// A context for the columns in `order` (kinds), degrees.
    fn context_of(order: &[Kind]) -> Context<'static> {
        let at = |k: Kind| order.iter().position(|&x| x == k);
        let (sensor, point, az, el) = (
            at(Kind::Sensor).unwrap(),
            at(Kind::Point).unwrap(),
            at(Kind::Azimuth).unwrap(),
            at(Kind::Elevation).unwrap(),
        );
        let time = at(Kind::Time);
        Context {
            columns: order.len(),
            sensor,
            point,
            az,
            el,
            time,
            radians: false,
            sensor_index: HashMap::from([("S1", 0), ("S2", 1)]),
            point_index: HashMap::from([("P1", 0), ("P 2", 1)]),
            kinds: kinds_of(order.len(), sensor, point, az, el, time),
        }
    }

    /// What a parse gave, comparable.
    type Runs = Vec<(usize, usize, usize, bool)>;
    fn summary(p: &super::Parsed) -> (Runs, Vec<u64>, Vec<u64>, Vec<u64>) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let runs = p
            .runs
            .iter()
            .map(|r| (r.sensor, r.point, r.len, r.timed))
            .collect();
        (runs, bits(&p.az), bits(&p.el), bits(&p.time))
    }

    /// Plain blocks in every column order, line ending and blank-line layout: the strict
    /// parser takes them (so it really runs) and gives the general parser's samples.
    #[test]
    fn the_strict_parser_takes_plain_blocks_and_agrees_with_the_general_one() {
        use Kind::*;
        let orders: [&[Kind]; 5] = [
            &[Sensor, Point, Azimuth, Elevation],
            &[Azimuth, Elevation, Sensor, Point],
            &[Sensor, Time, Point, Azimuth, Elevation],
            &[Point, Sensor, Elevation, Azimuth, Time],
            &[Time, Azimuth, Point, Elevation, Sensor],
        ];
        let mut taken = 0;
        for order in orders {
            let c = context_of(order);
            for (eol, final_eol, blanks) in [
                ("\n", true, false),
                ("\r\n", true, true),
                ("\n", false, true),
                ("\r\n", false, false),
            ] {
                let mut text = String::new();
                for k in 0..60usize {
                    let field = |kind: Kind| match kind {
                        Sensor => ["S1", "S2"][(k / 7) % 2].to_string(),
                        Point => ["P1", "P 2"][(k / 5) % 2].to_string(),
                        Azimuth => format!("{}", (k as f64 * 7.3).sin() * 179.5),
                        Elevation => format!("{:e}", (k as f64 * 1.1).cos() * 89.0),
                        // Some times empty (a series then keeps none).
                        Time if k % 9 == 4 => String::new(),
                        Time => format!("{}", k as f64 * 0.05),
                    };
                    let line: Vec<String> = order.iter().map(|&kind| field(kind)).collect();
                    text.push_str(&line.join(","));
                    text.push_str(eol);
                    if blanks && k % 11 == 3 {
                        text.push_str(eol);
                    }
                }
                if !final_eol {
                    text.truncate(text.len() - eol.len());
                }
                let bytes = text.as_bytes();
                let strict = parse_block_strict(bytes, &c, None);
                let general = super::parse_block(bytes, &c, None).unwrap();
                let strict = strict
                    .ok()
                    .unwrap_or_else(|| panic!("refused {order:?} {eol:?}"));
                assert_eq!(summary(&strict), summary(&general), "{order:?} {eol:?}");
                assert_eq!(strict.az.len(), 60);
                taken += 1;
            }
        }
        assert_eq!(taken, 20);
    }

    fn context(time: bool) -> Context<'static> {
        let columns = if time { 5 } else { 4 };
        let time = time.then_some(4);
        Context {
            columns,
            sensor: 0,
            point: 1,
            az: 2,
            el: 3,
            time,
            radians: false,
            sensor_index: HashMap::from([("S1", 0), ("S2", 1)]),
            point_index: HashMap::from([("P1", 0), ("P 2", 1)]),
            kinds: kinds_of(columns, 0, 1, 2, 3, time),
        }
    }

    #[test]
    fn starts_with_is_the_slice_method() {
        let base: Vec<u8> = (0..48u8).map(|k| b'A' + k % 26).collect();
        for len in 1..=40 {
            let lead = &base[..len];
            assert!(super::starts_with(&base, lead), "{len}");
            assert!(
                !super::starts_with(&base[..len - 1], lead),
                "short input {len}"
            );
            for at in 0..len {
                let mut other = base.clone();
                other[at] ^= 0x20;
                assert_eq!(
                    super::starts_with(&other, lead),
                    other.starts_with(lead),
                    "{len} {at}"
                );
            }
        }
    }

    #[test]
    fn the_strict_parser_reads_plain_lines_and_leaves_the_rest() {
        let c = context(true);
        assert_eq!(
            c.kinds.as_deref(),
            Some(
                &[
                    Kind::Sensor,
                    Kind::Point,
                    Kind::Azimuth,
                    Kind::Elevation,
                    Kind::Time
                ][..]
            )
        );
        let block = b"S1,P1,1.5,2,0.1\r\nS1,P1,+3,4e-1,\n\nS2,P 2,.5,5.,7\r\n\r\nS2,P 2,-180,90,8";
        let p = parse_block_strict(block, &c, None).ok().unwrap();
        let degrees = |v: &[f64]| v.iter().map(|x| x.to_degrees()).collect::<Vec<_>>();
        assert_eq!(p.runs.len(), 2);
        assert_eq!(
            (p.runs[0].len, p.runs[0].timed, p.runs[1].len),
            (2, false, 2)
        );
        assert_eq!(p.az, [1.5f64, 3.0, 0.5, -180.0].map(f64::to_radians));
        let el = degrees(&p.el);
        assert!(
            el.iter()
                .zip([2.0, 0.4, 5.0, 90.0])
                .all(|(a, b)| (a - b).abs() < 1e-12)
        );
        assert_eq!(p.time[0], 0.1);
        assert!(p.time[1].is_nan());
        assert_eq!(p.time[2..], [7.0, 8.0]);
        // Lines of any other form go to the general parser (valid or not).
        for other in [
            " S1,P1,1,2,3\n",
            "#c\nS1,P1,1,2,3\n",
            "S1,P1, 1,2,3\n",
            "S1,P1,1 ,2,3\n",
            "\"S1\",P1,1,2,3\n",
            "S1,P1,1,2,3,4\n",
            "S1,P1,1,2\n",
            "S1,P1,1,2,3\rS1,P1,1,2,3\n",
            "S1,P1,1,2,3\n\t\n",
            "S1,P1,181,2,3\n",
            "S1,P1,1,2,inf\n",
            "S3,P1,1,2,3\n",
            "S1,P1,1e,2,3\n",
        ] {
            assert!(
                parse_block_strict(other.as_bytes(), &c, None).is_err(),
                "{other:?}"
            );
        }
        // The ids-then-angles layout, where a line with the line before's ids is read in one
        // go: the same samples as line by line, and the same refusals after such a line.
        let c = context(false);
        let block = b"S1,P1,1.5,2\nS1,P1,+3,4e-1\r\nS1,P1,.5,5.\n\nS1,P 2,1,1\nS1,P 2,-180,90";
        let p = parse_block_strict(block, &c, None).ok().unwrap();
        assert_eq!(
            p.runs
                .iter()
                .map(|r| (r.sensor, r.point, r.len))
                .collect::<Vec<_>>(),
            [(0, 0, 3), (0, 1, 2)]
        );
        assert_eq!(p.az, [1.5f64, 3.0, 0.5, 1.0, -180.0].map(f64::to_radians));
        assert_eq!(p.el[4], 90f64.to_radians());
        // A longer lead than a word, and one shorter.
        let mut long = context(false);
        long.sensor_index = HashMap::from([("SENSOR-0001", 0)]);
        long.point_index = HashMap::from([("POINT-000001", 0), ("P", 1)]);
        let block =
            b"SENSOR-0001,POINT-000001,1,2\nSENSOR-0001,POINT-000001,3,4\nSENSOR-0001,P,5,6\n";
        let p = parse_block_strict(block, &long, None).ok().unwrap();
        assert_eq!(p.runs.iter().map(|r| r.len).collect::<Vec<_>>(), [2, 1]);
        let mut short = context(false);
        short.sensor_index = HashMap::from([("S", 0)]);
        short.point_index = HashMap::from([("P", 0), ("Q", 1)]);
        let p = parse_block_strict(b"S,P,1,2\nS,P,3,4\nS,Q,5,6\nS,P,7,8", &short, None)
            .ok()
            .unwrap();
        assert_eq!(p.runs.iter().map(|r| r.len).collect::<Vec<_>>(), [2, 1, 1]);
        for second in [
            "S1,P1,1,2,3\n",
            "S1,P1,1\n",
            "S1,P1,1,\n",
            "S1,P1,,2\n",
            "S1,P1,1,2 \n",
            "S1,P1,1, 2\n",
            "S1,P1,1,2\rS1,P1,1,2\n",
            "S1,P1,181,2\n",
            "S1,P1,1,91\n",
            "S1,P1,nan,2\n",
            "S1,P1,1,inf\n",
            "S1,P1,1e,2\n",
            "S1,P1,1,\"2\"\n",
            "S1,P1x,1,2\n",
        ] {
            let block = format!("S1,P1,1,2\n{second}");
            assert!(
                parse_block_strict(block.as_bytes(), &c, None).is_err(),
                "{second:?}"
            );
        }
        // Other columns: always the general parser.
        let mut c = context(false);
        c.kinds = kinds_of(5, 0, 1, 2, 3, None);
        assert!(c.kinds.is_none());
        assert!(parse_block_strict(b"S1,P1,1,2,x\n", &c, None).is_err());
    }

    /// What the exact reader makes of a whole field: `str::parse`, finite values only.
    fn exact(text: &str) -> Option<u64> {
        text.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .map(f64::to_bits)
    }

    /// What the strict parser makes of the field `text` followed by a comma (and the rest of
    /// a line, so that a short number is read by the fast path): a value only when the number
    /// is the whole field.
    fn strict(text: &str) -> Option<u64> {
        let bytes = format!("{text},-12.248077323636938,S001,S001-P01,1.5,2.5\n");
        match parse_plain(bytes.as_bytes(), 0) {
            Some((v, end)) if end == text.len() && v.is_finite() => Some(v.to_bits()),
            _ => None,
        }
    }

    #[test]
    fn a_plain_number_is_the_exact_readers_number_or_is_refused() {
        let edge = [
            "0",
            "-0",
            "+0",
            "1",
            "-1",
            "+1.5",
            ".5",
            "5.",
            "-.5",
            "1e5",
            "1E-5",
            "1e+5",
            "1.e5",
            ".e5",
            "e5",
            "1e",
            "1e+",
            "-",
            "+",
            ".",
            "",
            "inf",
            "-infinity",
            "NaN",
            "1e400",
            "1e-400",
            "4.9e-324",
            "2.2250738585072011e-308",
            "179.99999999999997",
            "29.146054191972652",
            "-12.248077323636938",
            "0x10",
            "1_0",
            "1.2.3",
            "--1",
            "+-1",
            "00012.5000",
            "9007199254740993",
            "1234567890123456789012345678901234567890",
            "0.000000000000000000000000000000000000001234",
            "1,5",
            " 1",
            "1 ",
            "١",
        ];
        // Both ways: the strict parser reads every whole field the exact reader reads, and
        // nothing else.
        for text in edge {
            assert_eq!(strict(text), exact(text), "{text:?}");
        }
        // A few the strict parser must read itself (the common forms).
        for text in [
            "29.146054191972652",
            "-0.5",
            "180",
            "1e-3",
            "+2.5",
            ".5",
            "7.",
        ] {
            assert_eq!(strict(text), exact(text), "{text:?}");
            assert!(strict(text).is_some(), "{text:?}");
        }
    }

    #[test]
    fn random_numbers_and_near_numbers_agree_with_the_exact_reader() {
        // Strings over the alphabet of numbers, and printed f64s of every magnitude.
        let alphabet = b"0123456789.eE+-";
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..40_000 {
            let len = (next() % 14) as usize;
            let text: String = (0..len)
                .map(|_| alphabet[(next() % alphabet.len() as u64) as usize] as char)
                .collect();
            assert_eq!(strict(&text), exact(&text), "{text:?}");
            let v = f64::from_bits(next());
            if v.is_finite() {
                for text in [format!("{v}"), format!("{v:e}"), format!("{v:.3}")] {
                    assert_eq!(strict(&text), exact(&text), "{text:?}");
                }
            }
        }
    }
}
