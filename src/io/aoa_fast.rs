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
//! so memory stays bounded.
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
use super::{IoError, Progress, Visit, Warning};

/// The default block size (bytes).
pub(crate) const BLOCK_SIZE: usize = 8 << 20;

/// How much of the file start may hold the lines up to the header.
const HEAD_LIMIT: u64 = 1 << 20;

/// How the fast path runs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Options {
    /// Bytes per block (a block is longer when a line is).
    pub block_size: usize,
    /// Worker threads (at least one).
    pub workers: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            block_size: BLOCK_SIZE,
            workers: std::thread::available_parallelism().map_or(1, |n| n.get().clamp(1, 8)),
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
    options: Options,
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
    options: Options,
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
    loop {
        let mut bytes = spare.take().unwrap_or_default();
        bytes.clear();
        bytes.reserve(carry.len() + block_size);
        bytes.append(&mut carry);
        let want = if bytes.len() < block_size {
            block_size - bytes.len()
        } else {
            block_size
        } as u64;
        let got = (&mut file).take(want).read_to_end(&mut bytes).ok()?;
        let at_end = (got as u64) < want;
        let cut = if at_end {
            bytes.len()
        } else {
            match memchr::memrchr(b'\n', &bytes) {
                Some(k) => k + 1,
                None => {
                    // A line longer than a block: read on.
                    carry = bytes;
                    let more = carry.len() + block_size;
                    carry.reserve(more);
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
        let answer = parse_block(&block.bytes, context, pools.parsed.take()).map(|mut p| {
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
    let guess = n / 48 + 1;
    let mut p = spare.unwrap_or_else(|| Parsed {
        runs: Vec::new(),
        az: Vec::with_capacity(guess),
        el: Vec::with_capacity(guess),
        time: Vec::with_capacity(if c.time.is_some() { guess } else { 0 }),
        end: 0,
    });
    p.runs.clear();
    p.az.clear();
    p.el.clear();
    p.time.clear();
    let (az_range, el_range) = if c.radians {
        (std::f64::consts::PI, std::f64::consts::FRAC_PI_2)
    } else {
        (180.0, 90.0)
    };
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
        let (az, el) = if c.radians {
            (az, el)
        } else {
            (az.to_radians(), el.to_radians())
        };
        match p.runs.last_mut() {
            Some(r) if r.sensor == sensor && r.point == point => {
                r.len += 1;
                r.timed &= time.is_some();
            }
            _ => p.runs.push(Run {
                sensor,
                point,
                len: 1,
                timed: time.is_some(),
            }),
        }
        p.az.push(az);
        p.el.push(el);
        if c.time.is_some() {
            p.time.push(time.unwrap_or(f64::NAN));
        }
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
) -> MergeEnd {
    let mut series: Vec<SampleSeries> = Vec::new();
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
                    series.len() - 1
                }),
            };
            last = Some((run.sensor, run.point, index));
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
