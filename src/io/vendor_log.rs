//! Vendor AoA logs that `--aoa` also reads, recognised by their content (CONVENTIONS "Vendor
//! logs"; docs/file-formats.md "Vendor logs" gives the sources of every convention below):
//!
//! * **u-blox `+UUDF`** — the unsolicited AT event of u-blox AoA anchors (u-connectLocate),
//!   one a line:
//!
//!   ```text
//!   +UUDF:<tag>,<rssi>,<azimuth>,<elevation>,<reserved>,<channel>,"<anchor>","<user>",<timestamp_ms>,<counter>
//!   ```
//!
//!   sensor id = the anchor id, time = `timestamp_ms / 1000` s. The angles are whole degrees:
//!   the samples of one series are quantised to 1° (see [`crate::aggregate`] for how the
//!   aggregator keeps its scale honest then).
//! * **Silicon Labs** — the angle messages of the RTL locator host as
//!   `mosquitto_sub -v -t 'silabs/aoa/angle/#'` prints them:
//!
//!   ```text
//!   silabs/aoa/angle/<locator>/<tag> {"azimuth": …, "elevation": …, "sequence": …, …}
//!   ```
//!
//!   sensor id = the locator id; the log has no times (sample order = line order).
//!
//! Each vendor's angles are mapped to the Boresight sensor frame (+x boresight, +y left, +z up;
//! azimuth positive to the left, elevation positive up) by [`ublox_to_boresight`] and
//! [`silabs_to_boresight`].
//!
//! A log holds the samples of every tag the sensors heard; `tag` picks one (required when
//! there are several). Samples reach points by `visits` (by time, u-blox only) or all go to
//! one `point` (a log recorded with the tag standing at one point). Errors name the file, line
//! and column: an unknown sensor, a malformed line, an angle outside its range.

use std::collections::HashMap;
use std::io::BufRead;
use std::path::Path;

use crate::model::{SampleSeries, Sensor, SurveyPoint};

use super::{IoError, Located, Visit, Warning};

/// A vendor log format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VendorFormat {
    /// u-blox `+UUDF` AT events.
    UbloxUudf,
    /// Silicon Labs angle messages as `mosquitto_sub -v` prints them.
    SilabsMqtt,
}

impl VendorFormat {
    /// The format's name in messages.
    pub const fn name(self) -> &'static str {
        match self {
            Self::UbloxUudf => "u-blox +UUDF log",
            Self::SilabsMqtt => "Silicon Labs angle log (mosquitto_sub -v)",
        }
    }
}

/// The MQTT topic prefix of Silicon Labs angle messages.
pub const SILABS_ANGLE_TOPIC: &str = "silabs/aoa/angle/";

/// The vendor format of a file that starts with `head` (its first few kilobytes), if it is
/// one: a u-blox log's first event, or a Silicon Labs angle message, before any line that is
/// neither empty, a `#` comment nor other AT output (`+…`, `AT…`, `OK`, `ERROR`: a terminal
/// capture of an anchor starts with its boot and configuration lines).
pub fn sniff_vendor_format(head: &[u8]) -> Option<VendorFormat> {
    let text = String::from_utf8_lossy(head);
    for line in text.lines().map(str::trim) {
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if line.starts_with("+UUDF:") {
            return Some(VendorFormat::UbloxUudf);
        }
        if line.starts_with(SILABS_ANGLE_TOPIC) {
            return Some(VendorFormat::SilabsMqtt);
        }
        let at_output = line.starts_with('+')
            || line.starts_with("AT")
            || line == "OK"
            || line.starts_with("ERROR");
        if !at_output {
            return None;
        }
    }
    None
}

/// How the samples of a vendor log reach points and which tag they are.
#[derive(Debug, Clone, Copy, Default)]
pub struct VendorOptions<'a> {
    /// The tag whose samples to read (`None`: the log must hold one tag only).
    pub tag: Option<&'a str>,
    /// Every sample belongs to this point (a log recorded at one point).
    pub point: Option<&'a str>,
}

/// u-blox anchor angles (degrees) to Boresight azimuth and elevation (rad): the anchor's
/// azimuth grows to its *right* (seen from behind, the way the Girolami et al. u-blox data set
/// recorded it; Boresight's grows to the left), its elevation up, both about the boresight out
/// of the antenna board, so `azimuth = −azimuth_ublox`, `elevation = elevation_ublox`.
pub fn ublox_to_boresight(azimuth_deg: f64, elevation_deg: f64) -> (f64, f64) {
    (-azimuth_deg.to_radians(), elevation_deg.to_radians())
}

/// The inverse of [`ublox_to_boresight`] (degrees, not rounded).
pub fn boresight_to_ublox(azimuth_rad: f64, elevation_rad: f64) -> (f64, f64) {
    (-azimuth_rad.to_degrees(), elevation_rad.to_degrees())
}

/// Silicon Labs locator angles (degrees) to Boresight azimuth and elevation (rad).
///
/// Silicon Labs measures in the locator frame `L`: the antenna board in the `x_L, y_L` plane,
/// `z_L` out of its front; azimuth in the board plane from `x_L` towards `y_L`, elevation from
/// the board plane (90° = straight out of the board). The direction of the tag is
/// `d_L = (cos el cos az, cos el sin az, sin el)`. Boresight's sensor frame is taken as
/// `x = z_L` (boresight), `y = y_L` (left), `z = −x_L` (top), so
///
/// ```text
/// azimuth   = atan2(cos el · sin az, sin el)
/// elevation = asin(−cos el · cos az)
/// ```
///
/// Which board edge is "top" is a choice (the calibration's roll absorbs it): with it, a tag
/// straight out of the board is (0°, 0°), Silicon Labs (az 90°, el 60°) is 30° to the left and
/// (180°, 70°) is 20° up.
pub fn silabs_to_boresight(azimuth_deg: f64, elevation_deg: f64) -> (f64, f64) {
    let (sa, ca) = azimuth_deg.to_radians().sin_cos();
    let (se, ce) = elevation_deg.to_radians().sin_cos();
    ((ce * sa).atan2(se), (-ce * ca).clamp(-1.0, 1.0).asin())
}

/// The inverse of [`silabs_to_boresight`] (degrees).
pub fn boresight_to_silabs(azimuth_rad: f64, elevation_rad: f64) -> (f64, f64) {
    let (sa, ca) = azimuth_rad.sin_cos();
    let (se, ce) = elevation_rad.sin_cos();
    // d_L = (−z, y, x) of the sensor-frame direction (cos e cos a, cos e sin a, sin e).
    let (x_l, y_l, z_l) = (-se, ce * sa, ce * ca);
    (
        y_l.atan2(x_l).to_degrees(),
        z_l.atan2(x_l.hypot(y_l)).to_degrees(),
    )
}

/// Where in one vendor line or message a problem is (1-based, in characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MessagePlace {
    /// A column of a u-blox line.
    Line {
        /// 1-based column.
        column: usize,
    },
    /// A column of a Silicon Labs message's MQTT topic.
    Topic {
        /// 1-based column.
        column: usize,
    },
    /// A place in a Silicon Labs message's JSON payload.
    Payload {
        /// 1-based line of the payload (`cJSON_Print` spreads one over several).
        line: usize,
        /// Column in that line (serde_json's count).
        column: usize,
    },
}

impl std::fmt::Display for MessagePlace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::Line { column } => write!(f, "column {column}"),
            Self::Topic { column } => write!(f, "topic column {column}"),
            Self::Payload { line: 1, column } => write!(f, "payload column {column}"),
            Self::Payload { line, column } => write!(f, "payload line {line}, column {column}"),
        }
    }
}

/// Why one vendor line or message could not be read (the file reader adds the file and line;
/// a live source the topic or the line number).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{place}: {message}")]
pub struct MessageError {
    /// Where in the line or message.
    pub place: MessagePlace,
    /// What is wrong.
    pub message: String,
}

impl MessageError {
    fn new(place: MessagePlace, message: impl Into<String>) -> Self {
        Self {
            place,
            message: message.into(),
        }
    }
}

/// One angle sample of a vendor line or message, already in the Boresight convention,
/// borrowing its ids from the text it was read from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VendorSample<'a> {
    /// The tag id.
    pub tag: &'a str,
    /// The sensor id (u-blox anchor id, Silicon Labs locator id).
    pub sensor: &'a str,
    /// Azimuth (rad), CONVENTIONS sensor frame: positive to the sensor's left.
    pub azimuth_rad: f64,
    /// Elevation (rad): positive up.
    pub elevation_rad: f64,
    /// The sensor's time of the sample (s; u-blox `timestamp_ms / 1000`; Silicon Labs: none).
    pub time_s: Option<f64>,
    /// Where the sensor id is, for messages about it.
    pub sensor_place: MessagePlace,
}

/// What one vendor line or message held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VendorMessage<'a> {
    /// An angle sample.
    Angle(VendorSample<'a>),
    /// A Silicon Labs angle message whose angle the locator could not compute (`null`): not
    /// an error, not a sample.
    NoAngle,
    /// Not angle data: other AT output between u-blox events (`OK`, `+STARTUP`, echoes), or
    /// another topic than [`SILABS_ANGLE_TOPIC`] (positions, corrections).
    Other,
}

/// Splits `line` at commas outside double quotes: `(field without its quotes, 1-based column)`.
fn split_fields(line: &str, first_column: usize) -> Vec<(&str, usize)> {
    let mut out = Vec::with_capacity(10);
    let mut start = 0;
    let mut quoted = false;
    let mut push = |from: usize, to: usize| {
        let f = line[from..to].trim();
        let f = f
            .strip_prefix('"')
            .and_then(|f| f.strip_suffix('"'))
            .unwrap_or(f);
        out.push((f, first_column + line[..from].chars().count()));
    };
    for (k, c) in line.char_indices() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => {
                push(start, k);
                start = k + 1;
            }
            _ => {}
        }
    }
    push(start, line.len());
    out
}

/// Reads one u-blox line (without its line end; leading blanks already trimmed): a `+UUDF`
/// event is an [`VendorMessage::Angle`], any other AT output [`VendorMessage::Other`]. This
/// one function reads the lines of a log file and of a live serial port alike.
pub fn parse_ublox_line(line: &str) -> Result<VendorMessage<'_>, MessageError> {
    let err =
        |column: usize, message: String| MessageError::new(MessagePlace::Line { column }, message);
    let Some(rest) = line.strip_prefix("+UUDF:") else {
        // Other AT output (OK, +STARTUP, echoes) between the events is not angle data.
        return Ok(VendorMessage::Other);
    };
    let fields = split_fields(rest, 7);
    if fields.len() < 9 {
        return Err(err(
            1,
            format!(
                "a +UUDF event has 10 fields (tag,rssi,azimuth,elevation,reserved,channel,\"anchor\",\"user\",timestamp_ms,counter); this one has {}",
                fields.len()
            ),
        ));
    }
    let number_at = |k: usize, name: &str| -> Result<f64, MessageError> {
        let (text, column) = fields[k];
        let v: f64 = text.parse().map_err(|_| {
            err(
                column,
                format!("'{name}': \"{}\" is not a number", text.escape_debug()),
            )
        })?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(err(column, format!("'{name}' is not a finite number")))
        }
    };
    let azimuth_deg = number_at(2, "azimuth")?;
    let elevation_deg = number_at(3, "elevation")?;
    for (k, name, v) in [(2, "azimuth", azimuth_deg), (3, "elevation", elevation_deg)] {
        if !(-90.0..=90.0).contains(&v) {
            return Err(err(
                fields[k].1,
                format!("'{name}' = {v} is outside [-90, 90] (u-blox angles are ±90°)"),
            ));
        }
    }
    let timestamp_ms = number_at(8, "timestamp_ms")?;
    let (anchor, anchor_column) = fields[6];
    if anchor.is_empty() {
        return Err(err(anchor_column, "the anchor id is empty".into()));
    }
    let (azimuth_rad, elevation_rad) = ublox_to_boresight(azimuth_deg, elevation_deg);
    Ok(VendorMessage::Angle(VendorSample {
        tag: fields[0].0,
        sensor: anchor,
        azimuth_rad,
        elevation_rad,
        time_s: Some(timestamp_ms / 1000.0),
        sensor_place: MessagePlace::Line {
            column: anchor_column,
        },
    }))
}

/// Tracks the JSON brace depth over `text` (braces inside strings not counted) in the state
/// `(depth, in_string, escaped)`.
fn brace_depth(text: &str, state: &mut (i64, bool, bool)) {
    for c in text.chars() {
        let (depth, in_string, escaped) = state;
        if *in_string {
            if *escaped {
                *escaped = false;
            } else if c == '\\' {
                *escaped = true;
            } else if c == '"' {
                *in_string = false;
            }
            continue;
        }
        match c {
            '"' => *in_string = true,
            '{' => *depth += 1,
            '}' => *depth -= 1,
            _ => {}
        }
    }
}

/// Reads one Silicon Labs MQTT message: `topic` (`silabs/aoa/angle/<locator>/<tag>`; any other
/// topic is [`VendorMessage::Other`]) and its JSON `payload` (`{"azimuth": …, "elevation": …,
/// …}`, in degrees). A `null` angle is [`VendorMessage::NoAngle`]. This one function reads the
/// messages of a `mosquitto_sub -v` log and of a live broker alike.
pub fn parse_silabs_message<'a>(
    topic: &'a str,
    payload: &str,
) -> Result<VendorMessage<'a>, MessageError> {
    let Some(ids) = topic.strip_prefix(SILABS_ANGLE_TOPIC) else {
        return Ok(VendorMessage::Other);
    };
    let topic_place = MessagePlace::Topic {
        column: SILABS_ANGLE_TOPIC.len() + 1,
    };
    let payload_start = MessagePlace::Payload { line: 1, column: 1 };
    let bad_topic = || {
        MessageError::new(
            topic_place,
            format!("the topic needs <locator>/<tag> after {SILABS_ANGLE_TOPIC}"),
        )
    };
    let (locator, tag) = ids.split_once('/').ok_or_else(bad_topic)?;
    if locator.is_empty() || tag.is_empty() || tag.contains('/') {
        return Err(bad_topic());
    }
    let value: serde_json::Value = serde_json::from_str(payload).map_err(|e| {
        // serde_json's message ends with its place in the payload; the error has it apart.
        let text = e.to_string();
        let what = text
            .rsplit_once(" at line ")
            .map_or(text.as_str(), |(w, _)| w);
        MessageError::new(
            MessagePlace::Payload {
                line: e.line().max(1),
                column: e.column(),
            },
            format!("the payload is not JSON: {what}"),
        )
    })?;
    let angle = |key: &str, range: f64| -> Result<Option<f64>, MessageError> {
        let v = value.get(key).ok_or_else(|| {
            MessageError::new(payload_start, format!("the payload has no \"{key}\""))
        })?;
        if v.is_null() {
            return Ok(None);
        }
        let x = v.as_f64().ok_or_else(|| {
            MessageError::new(payload_start, format!("\"{key}\" is not a number ({v})"))
        })?;
        if !(-range..=range).contains(&x) {
            return Err(MessageError::new(
                payload_start,
                format!("\"{key}\" = {x} is outside [-{range}, {range}]"),
            ));
        }
        Ok(Some(x))
    };
    let azimuth = angle("azimuth", 180.0)?;
    let elevation = angle("elevation", 90.0)?;
    let (Some(azimuth_deg), Some(elevation_deg)) = (azimuth, elevation) else {
        return Ok(VendorMessage::NoAngle);
    };
    let (azimuth_rad, elevation_rad) = silabs_to_boresight(azimuth_deg, elevation_deg);
    Ok(VendorMessage::Angle(VendorSample {
        tag,
        sensor: locator,
        azimuth_rad,
        elevation_rad,
        time_s: None,
        sensor_place: topic_place,
    }))
}

/// One line or message of a vendor log file as [`stream_log`] meets it.
pub(crate) struct LogItem<'a> {
    /// What it held.
    pub(crate) message: VendorMessage<'a>,
    /// `(line, column)` of the sample's sensor id in the file, for messages.
    pub(crate) sensor_at: (usize, usize),
}

/// A line or message of a log file as read: its content, or why it could not be read.
pub(crate) type LogItemResult<'a> = Result<LogItem<'a>, LogItemError>;

/// A line or message of a log file that could not be read: the error (file:line:column) and
/// the item's text.
pub(crate) struct LogItemError {
    /// The error, placed in the file.
    pub(crate) error: IoError,
    /// The text of the line or message.
    pub(crate) raw: String,
}

/// The samples of one tag, grouped as they are read.
#[derive(Default)]
struct TagSeries {
    series: Vec<SampleSeries>,
    index: HashMap<(usize, usize), usize>,
    /// Samples of the tag, and of those the ones in no visit.
    samples: usize,
    unassigned: usize,
    /// The first sample naming a sensor not in the project.
    unknown_sensor: Option<IoError>,
}

/// Groups the samples of every tag by (sensor, point) while the log streams past: the samples
/// are stored once, in their series; the ids only as indices.
struct Groups<'p> {
    file: &'p Path,
    sensor_index: HashMap<&'p str, usize>,
    sensors: &'p [Sensor],
    /// The point of every sample, or by time in these visits.
    point: Option<&'p str>,
    visits: Vec<&'p Visit>,
    tags: Vec<String>,
    tag_index: HashMap<String, usize>,
    per_tag: Vec<TagSeries>,
    /// The point names of `visits` (and `point`), interned as indices.
    point_names: Vec<&'p str>,
    visit_point: Vec<usize>,
    no_angle: usize,
}

impl<'p> Groups<'p> {
    fn add(&mut self, s: &VendorSample<'_>, at: (usize, usize)) {
        let t = match self.tag_index.get(s.tag) {
            Some(&t) => t,
            None => {
                self.tags.push(s.tag.to_owned());
                self.per_tag.push(TagSeries::default());
                self.tag_index.insert(s.tag.to_owned(), self.tags.len() - 1);
                self.tags.len() - 1
            }
        };
        let group = &mut self.per_tag[t];
        group.samples += 1;
        let Some(&sensor) = self.sensor_index.get(s.sensor) else {
            if group.unknown_sensor.is_none() {
                group.unknown_sensor = Some(IoError::parse(
                    self.file,
                    at.0,
                    at.1,
                    format!("unknown sensor '{}' (not in the sensors file)", s.sensor),
                ));
            }
            return;
        };
        let point = if self.point.is_some() {
            0
        } else {
            match s.time_s.and_then(|t| super::aoa::visit_at(&self.visits, t)) {
                Some(k) => self.visit_point[k],
                None => {
                    group.unassigned += 1;
                    return;
                }
            }
        };
        let (series, names, sensors) = (&mut group.series, &self.point_names, self.sensors);
        let k = *group.index.entry((sensor, point)).or_insert_with(|| {
            series.push(SampleSeries::new(
                sensors[sensor].id.clone(),
                names[point].to_owned(),
            ));
            series.len() - 1
        });
        series[k].push(s.azimuth_rad, s.elevation_rad, s.time_s);
    }
}

/// A warning about the whole file (placed at its start).
fn warning_at_start(path: &Path, message: String) -> Warning {
    Warning {
        at: Located {
            file: path.to_path_buf(),
            line: 1,
            column: 1,
        },
        message,
    }
}

/// Reads the vendor log at `path` into sample series against the project's `sensors` and
/// `points` (module docs): one tag, points by `options.point` or by time in `visits`. The log
/// is streamed line by line; what is kept is the samples, in their series.
pub fn read_vendor_log(
    path: &Path,
    format: VendorFormat,
    sensors: &[Sensor],
    points: &[SurveyPoint],
    visits: Option<&[Visit]>,
    options: &VendorOptions<'_>,
) -> Result<(Vec<SampleSeries>, Vec<Warning>), IoError> {
    let at_start = |message: String| IoError::parse(path, 1, 1, message);
    let warn = |message: String| warning_at_start(path, message);
    let mut warnings = Vec::new();
    let point = match options.point {
        Some(p) if points.iter().any(|q| q.id == p) => Some(p),
        Some(p) => {
            return Err(IoError::parse(
                "<command line>",
                1,
                1,
                format!("unknown point '{p}' (not in the points file)"),
            ));
        }
        None => None,
    };
    if point.is_none() && format == VendorFormat::SilabsMqtt {
        return Err(at_start(
            "a Silicon Labs angle log has no times, so visits cannot place its samples: give the point the tag stood at (--at-point)".into(),
        ));
    }
    let mut sorted_visits: Vec<&Visit> = match (point, visits) {
        (Some(_), Some(_)) => {
            warnings.push(warn(
                "every sample is at the point given: the visits file is not used".into(),
            ));
            Vec::new()
        }
        (Some(_), None) => Vec::new(),
        (None, Some(v)) => v.iter().collect(),
        (None, None) => {
            return Err(at_start(format!(
                "a {} has no point column: give --visits (samples by time) or the point the tag stood at (--at-point)",
                format.name()
            )));
        }
    };
    sorted_visits.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
    let point_names: Vec<&str> = match point {
        Some(p) => vec![p],
        None => sorted_visits.iter().map(|v| v.point.as_str()).collect(),
    };
    let mut groups = Groups {
        file: path,
        sensor_index: super::aoa::index_of(sensors.iter().map(|s| s.id.as_str())),
        sensors,
        point,
        visit_point: (0..sorted_visits.len()).collect(),
        visits: sorted_visits,
        tags: Vec::new(),
        tag_index: HashMap::new(),
        per_tag: Vec::new(),
        point_names,
        no_angle: 0,
    };
    super::note_file_access("read", path);
    let file = std::fs::File::open(path).map_err(|e| IoError::io(path, e))?;
    let mut reader = std::io::BufReader::with_capacity(1 << 16, file);
    stream_log(path, format, &mut reader, &mut |item| {
        let item = item.map_err(|e| e.error)?;
        match item.message {
            VendorMessage::Angle(s) => groups.add(&s, item.sensor_at),
            VendorMessage::NoAngle => groups.no_angle += 1,
            VendorMessage::Other => {}
        }
        Ok(())
    })?;
    finish(path, format, groups, options.tag, warnings)
}

/// Place of a [`MessagePlace`] of the item starting on line `number` in the file:
/// `(line, column)`; `json_column` is where the payload starts on that line.
fn place_in_file(place: MessagePlace, number: usize, json_column: usize) -> (usize, usize) {
    match place {
        MessagePlace::Line { column } | MessagePlace::Topic { column } => (number, column),
        MessagePlace::Payload { line, column } if line <= 1 => {
            (number, json_column + column.saturating_sub(1))
        }
        MessagePlace::Payload { line, column } => (number + line - 1, column),
    }
}

/// Reads every line of `reader` (the vendor log `path` of `format`) and hands each line or
/// message to `each`, read by [`parse_ublox_line`] or [`parse_silabs_message`], with its
/// errors placed at file:line:column. `each` decides whether an error stops the reading
/// (returning it) or not; an error of the file itself (I/O, not UTF-8, a payload that never
/// closes) always does.
pub(crate) fn stream_log(
    path: &Path,
    format: VendorFormat,
    reader: &mut impl BufRead,
    each: &mut dyn FnMut(LogItemResult<'_>) -> Result<(), IoError>,
) -> Result<(), IoError> {
    let mut line = String::new();
    let mut bytes = Vec::new();
    let mut number = 0;
    let mut read = |line: &mut String, number: &mut usize| -> Result<bool, IoError> {
        bytes.clear();
        let n = reader
            .read_until(b'\n', &mut bytes)
            .map_err(|e| IoError::io(path, e))?;
        *number += 1;
        while bytes.last().is_some_and(|b| *b == b'\n' || *b == b'\r') {
            bytes.pop();
        }
        line.clear();
        match std::str::from_utf8(&bytes) {
            Ok(text) => line.push_str(text),
            Err(e) => {
                let column = String::from_utf8_lossy(&bytes[..e.valid_up_to()])
                    .chars()
                    .count()
                    + 1;
                return Err(IoError::parse(
                    path,
                    *number,
                    column,
                    "not UTF-8 text (a vendor log is text)",
                ));
            }
        }
        Ok(n > 0)
    };
    let located = |e: MessageError, number: usize, json_column: usize, raw: &str| {
        let (line, column) = place_in_file(e.place, number, json_column);
        LogItemError {
            error: IoError::parse(path, line, column, e.message),
            raw: raw.to_owned(),
        }
    };
    while read(&mut line, &mut number)? {
        let trimmed = line.trim_start();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        match format {
            VendorFormat::UbloxUudf => {
                let item = match parse_ublox_line(trimmed) {
                    Ok(message) => {
                        let sensor_at = match message {
                            VendorMessage::Angle(s) => place_in_file(s.sensor_place, number, 1),
                            _ => (number, 1),
                        };
                        Ok(LogItem { message, sensor_at })
                    }
                    Err(e) => Err(located(e, number, 1, trimmed)),
                };
                each(item)?;
            }
            VendorFormat::SilabsMqtt => {
                // Other topics of the same subscription (positions, corrections) are not
                // angles; their payloads are skipped with them.
                let start = number;
                let is_angle = trimmed.starts_with(SILABS_ANGLE_TOPIC);
                let (topic, payload) = match trimmed.find(char::is_whitespace) {
                    Some(at) => trimmed.split_at(at),
                    None if is_angle => {
                        return Err(IoError::parse(
                            path,
                            start,
                            1,
                            "no payload after the topic (expected `topic {json}`, as mosquitto_sub -v prints)",
                        ));
                    }
                    None => (trimmed, ""),
                };
                let first = payload.trim_start();
                let json_column = line[..line.len() - first.len()].chars().count() + 1;
                let topic = topic.to_owned();
                // The payload: this line's rest, and the following lines until its braces close.
                let mut message = first.to_owned();
                let mut state = (0i64, false, false);
                brace_depth(first, &mut state);
                while state.0 > 0 || state.1 {
                    if !read(&mut line, &mut number)? {
                        return Err(IoError::parse(
                            path,
                            start,
                            json_column,
                            "the payload's JSON object does not close before the end of the file",
                        ));
                    }
                    message.push('\n');
                    message.push_str(&line);
                    brace_depth(&line, &mut state);
                }
                if !is_angle {
                    continue;
                }
                let item = match parse_silabs_message(&topic, &message) {
                    Ok(m) => {
                        let sensor_at = match m {
                            VendorMessage::Angle(s) => {
                                place_in_file(s.sensor_place, start, json_column)
                            }
                            _ => (start, 1),
                        };
                        Ok(LogItem {
                            message: m,
                            sensor_at,
                        })
                    }
                    Err(e) => Err(located(
                        e,
                        start,
                        json_column,
                        &format!("{topic} {message}"),
                    )),
                };
                each(item)?;
            }
        }
    }
    Ok(())
}

/// The chosen tag's series and the warnings about what was left out.
fn finish(
    path: &Path,
    format: VendorFormat,
    groups: Groups<'_>,
    tag: Option<&str>,
    mut warnings: Vec<Warning>,
) -> Result<(Vec<SampleSeries>, Vec<Warning>), IoError> {
    let at_start = |message: String| IoError::parse(path, 1, 1, message);
    let warn = |message: String| warning_at_start(path, message);
    let mut names: Vec<&str> = groups.tags.iter().map(String::as_str).collect();
    names.sort_unstable();
    let chosen = match tag {
        Some(t) => groups.tag_index.get(t).copied().ok_or_else(|| {
            at_start(format!(
                "no samples of tag '{t}' in this {} (it has: {})",
                format.name(),
                names.join(", ")
            ))
        })?,
        None if groups.tags.len() == 1 => 0,
        None if groups.tags.is_empty() => {
            return Err(at_start(format!(
                "no angle samples in this {}",
                format.name()
            )));
        }
        None => {
            return Err(at_start(format!(
                "this {} holds {} tags ({}): choose one with --tag (the Tag field of the import window)",
                format.name(),
                names.len(),
                names.join(", ")
            )));
        }
    };
    let total: usize = groups.per_tag.iter().map(|g| g.samples).sum();
    let tag_name = groups.tags[chosen].clone();
    let Some(mut group) = groups.per_tag.into_iter().nth(chosen) else {
        return Err(at_start(format!(
            "no angle samples in this {}",
            format.name()
        )));
    };
    if let Some(e) = group.unknown_sensor.take() {
        return Err(e);
    }
    if group.unassigned > 0 {
        warnings.push(warn(format!(
            "{} of {} samples of tag {tag_name} fall in no visit and are not calibration data",
            group.unassigned, group.samples
        )));
    }
    let others = total - group.samples;
    if others > 0 {
        warnings.push(warn(format!(
            "{others} samples of other tags left out (tag {tag_name} was read)"
        )));
    }
    if groups.no_angle > 0 {
        warnings.push(warn(format!(
            "{} messages had no angle (null) and were left out",
            groups.no_angle
        )));
    }
    Ok((group.series, warnings))
}
