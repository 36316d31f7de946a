//! The Live capture window: connect to a source, see the samples arrive per sensor, record
//! the tag at a point.
//!
//! It owns only what the user is typing (the source's fields, the point, the duration); the
//! connection and the recording live in [`crate::app::LiveCapture`] and change only through
//! [`CaptureCommand`]s.

use std::path::PathBuf;
use std::time::Instant;

use super::ViewCtx;
use crate::app::{AppCommand, CaptureCommand, LiveCapture};
use crate::capture::CaptureSource;
use crate::session::Connection;

/// Which kind of source the form is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SourceKind {
    /// Silicon Labs locators over MQTT.
    #[default]
    Mqtt,
    /// A u-blox anchor on a serial port.
    Serial,
    /// A recorded vendor log, replayed.
    Replay,
}

/// The window's view state.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureWindow {
    /// Shown.
    pub open: bool,
    /// The form's source kind.
    pub kind: SourceKind,
    /// MQTT broker host.
    pub host: String,
    /// MQTT broker port (as typed).
    pub port: String,
    /// MQTT topic filter.
    pub topic: String,
    /// Serial port path.
    pub serial_path: String,
    /// Serial baud rate (as typed).
    pub baud: String,
    /// Log to replay.
    pub replay_path: String,
    /// Replay speed (× real time).
    pub speed: f64,
    /// The point to record at.
    pub point: Option<String>,
    /// Record for this many seconds (0: until Stop).
    pub duration_s: f64,
    /// The selected point last followed (selecting another point makes it the point to
    /// record at).
    followed: Option<String>,
}

impl Default for CaptureWindow {
    fn default() -> Self {
        Self {
            open: false,
            kind: SourceKind::Mqtt,
            host: "localhost".into(),
            port: "1883".into(),
            topic: "silabs/aoa/angle/#".into(),
            serial_path: "/dev/ttyACM0".into(),
            baud: "115200".into(),
            replay_path: String::new(),
            speed: 1.0,
            point: None,
            duration_s: 0.0,
            followed: None,
        }
    }
}

impl CaptureWindow {
    /// Fills the form with `source` (the one connected, e.g. from `--capture`).
    pub fn show_source(&mut self, source: &CaptureSource) {
        match source {
            CaptureSource::Mqtt { host, port, topic } => {
                self.kind = SourceKind::Mqtt;
                self.host.clone_from(host);
                self.port = port.to_string();
                self.topic.clone_from(topic);
            }
            CaptureSource::Serial { path, baud_rate } => {
                self.kind = SourceKind::Serial;
                self.serial_path = path.display().to_string();
                self.baud = baud_rate.to_string();
            }
            CaptureSource::Replay { path, speed } => {
                self.kind = SourceKind::Replay;
                self.replay_path = path.display().to_string();
                self.speed = *speed;
            }
        }
    }

    /// The source the form describes, or what is wrong with it.
    pub fn source(&self) -> Result<CaptureSource, String> {
        match self.kind {
            SourceKind::Mqtt => {
                let port: u16 = self
                    .port
                    .trim()
                    .parse()
                    .map_err(|_| format!("port \"{}\" is not a number 1-65535", self.port))?;
                if self.host.trim().is_empty() {
                    return Err("type the broker's host".into());
                }
                Ok(CaptureSource::Mqtt {
                    host: self.host.trim().to_owned(),
                    port,
                    topic: self.topic.trim().to_owned(),
                })
            }
            SourceKind::Serial => {
                let baud_rate: u32 = self
                    .baud
                    .trim()
                    .parse()
                    .map_err(|_| format!("baud rate \"{}\" is not a number", self.baud))?;
                if self.serial_path.trim().is_empty() {
                    return Err("type the serial port (e.g. /dev/ttyACM0 or COM3)".into());
                }
                Ok(CaptureSource::Serial {
                    path: PathBuf::from(self.serial_path.trim()),
                    baud_rate,
                })
            }
            SourceKind::Replay => {
                if self.replay_path.trim().is_empty() {
                    return Err("type the log file to replay".into());
                }
                Ok(CaptureSource::Replay {
                    path: PathBuf::from(self.replay_path.trim()),
                    speed: self.speed,
                })
            }
        }
    }
}

/// A text field with its label, labelled for screen readers and tests.
fn field(ui: &mut egui::Ui, label: &str, text: &mut String, width: f32) {
    let l = ui.label(label);
    ui.add(egui::TextEdit::singleline(text).desired_width(width))
        .labelled_by(l.id);
}

/// A button with a shortcut text is announced (and found by tests) by its name alone.
fn named(response: egui::Response, name: &str) -> egui::Response {
    let enabled = response.enabled();
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, enabled, name));
    response
}

/// Shows the window.
pub fn window(ctx: &egui::Context, w: &mut CaptureWindow, live: &LiveCapture, v: &mut ViewCtx<'_>) {
    let mut open = w.open;
    egui::Window::new("Live capture")
        .open(&mut open)
        .default_width(520.0)
        .show(ctx, |ui| body(ui, w, live, v));
    if !open {
        v.commands
            .push(AppCommand::Capture(CaptureCommand::ShowWindow(false)));
    }
}

fn body(ui: &mut egui::Ui, w: &mut CaptureWindow, live: &LiveCapture, v: &mut ViewCtx<'_>) {
    let now = Instant::now();
    let rec = live.recorder();
    // The source.
    ui.horizontal_wrapped(|ui| {
        ui.label("Source:");
        ui.radio_value(&mut w.kind, SourceKind::Mqtt, "Silicon Labs (MQTT)");
        ui.radio_value(&mut w.kind, SourceKind::Serial, "u-blox (serial)");
        ui.radio_value(&mut w.kind, SourceKind::Replay, "Replay a log");
    });
    ui.horizontal_wrapped(|ui| match w.kind {
        SourceKind::Mqtt => {
            field(ui, "Broker", &mut w.host, 140.0);
            field(ui, "Port", &mut w.port, 50.0);
            field(ui, "Topic", &mut w.topic, 150.0);
        }
        SourceKind::Serial => {
            field(ui, "Serial port", &mut w.serial_path, 180.0);
            field(ui, "Baud", &mut w.baud, 70.0);
        }
        SourceKind::Replay => {
            field(ui, "Log file", &mut w.replay_path, 260.0);
            let l = ui.label("Speed");
            ui.add(
                egui::DragValue::new(&mut w.speed)
                    .range(0.1..=1000.0)
                    .suffix("x"),
            )
            .labelled_by(l.id);
        }
    });
    let form = w.source();
    ui.horizontal(|ui| {
        let running = live.is_running();
        if ui
            .add_enabled(
                form.is_ok(),
                egui::Button::new(if running { "Reconnect" } else { "Connect" }),
            )
            .clicked()
            && let Ok(source) = &form
        {
            v.commands
                .push(AppCommand::Capture(CaptureCommand::Connect(source.clone())));
        }
        if ui
            .add_enabled(running, egui::Button::new("Disconnect"))
            .clicked()
        {
            v.commands
                .push(AppCommand::Capture(CaptureCommand::Disconnect));
        }
        if let Err(e) = &form {
            ui.colored_label(ui.visuals().warn_fg_color, e);
        }
    });
    let (text, colour) = match rec.connection() {
        Connection::Idle => ("Not connected".to_owned(), ui.visuals().weak_text_color()),
        Connection::Connecting => (
            format!(
                "Connecting to {}",
                live.source().map(ToString::to_string).unwrap_or_default()
            ),
            ui.visuals().text_color(),
        ),
        Connection::Connected(d) => (
            format!("Connected: {d}"),
            egui::Color32::from_rgb(40, 150, 60),
        ),
        Connection::Disconnected { reason, retrying } => (
            format!(
                "Disconnected: {reason}{}",
                if *retrying { " (retrying)" } else { "" }
            ),
            ui.visuals().warn_fg_color,
        ),
        Connection::Ended(reason) => (format!("Ended: {reason}"), ui.visuals().warn_fg_color),
    };
    ui.colored_label(colour, text);
    let c = rec.counts();
    ui.label(format!(
        "{} samples received, {} recorded; {} malformed, {} without an angle, {} disconnects, {} of other tags, {} of sensors not in the project",
        c.samples, c.recorded, c.malformed, c.no_angle, c.disconnects, c.other_tag, c.unknown_sensor
    ));
    if let Some(e) = rec.last_malformed() {
        ui.colored_label(ui.visuals().warn_fg_color, format!("Last malformed: {e}"));
    }
    ui.separator();
    // What to record.
    let project = v.doc.project();
    let selected = match v.selection {
        crate::app::Selection::Point(id) => Some(id.clone()),
        _ => None,
    };
    if selected.is_some() && selected != w.followed {
        w.point.clone_from(&selected);
    }
    w.followed = selected;
    if w.point
        .as_ref()
        .is_none_or(|p| project.point_index(p).is_none())
    {
        w.point = project.points.first().map(|p| p.id.clone());
    }
    let recording = rec.recording();
    ui.add_enabled_ui(recording.is_none(), |ui| {
        ui.horizontal_wrapped(|ui| {
            let l = ui.label("Tag");
            let shown = rec
                .tag
                .clone()
                .unwrap_or_else(|| "the only one heard".into());
            egui::ComboBox::from_id_salt("capture-tag")
                .selected_text(shown)
                .show_ui(ui, |ui| {
                    if ui
                        .selectable_label(rec.tag.is_none(), "the only one heard")
                        .clicked()
                    {
                        v.commands
                            .push(AppCommand::Capture(CaptureCommand::SetTag(None)));
                    }
                    for (tag, n) in rec.tags() {
                        let chosen = rec.tag.as_ref() == Some(tag);
                        if ui
                            .selectable_label(chosen, format!("{tag} ({n})"))
                            .clicked()
                        {
                            v.commands
                                .push(AppCommand::Capture(CaptureCommand::SetTag(Some(
                                    tag.clone(),
                                ))));
                        }
                    }
                })
                .response
                .labelled_by(l.id);
            let l = ui.label("Point");
            egui::ComboBox::from_id_salt("capture-point")
                .selected_text(w.point.clone().unwrap_or_else(|| "none".into()))
                .show_ui(ui, |ui| {
                    for p in &project.points {
                        ui.selectable_value(&mut w.point, Some(p.id.clone()), &p.id);
                    }
                })
                .response
                .labelled_by(l.id);
            let l = ui.label("For");
            ui.add(
                egui::DragValue::new(&mut w.duration_s)
                    .range(0.0..=3600.0)
                    .speed(1.0)
                    .suffix(" s"),
            )
            .labelled_by(l.id)
            .on_hover_text("0: until Stop");
        });
    });
    ui.horizontal(|ui| {
        let ctx = ui.ctx().clone();
        let shortcut = |c: crate::app::UiCommand| c.shortcut_label(&ctx).unwrap_or_default();
        match recording {
            None => {
                let ok = live.is_running() && w.point.is_some();
                let record = egui::Button::new("Record")
                    .shortcut_text(shortcut(crate::app::UiCommand::RecordToggle));
                if named(ui.add_enabled(ok, record), "Record").clicked()
                    && let Some(point) = w.point.clone()
                {
                    let duration_s = (w.duration_s > 0.0).then_some(w.duration_s);
                    v.commands.push(AppCommand::Capture(CaptureCommand::Record {
                        point,
                        duration_s,
                    }));
                }
            }
            Some(r) => {
                let stop = egui::Button::new("Stop")
                    .shortcut_text(shortcut(crate::app::UiCommand::RecordToggle));
                if named(ui.add(stop), "Stop").clicked() {
                    v.commands.push(AppCommand::Capture(CaptureCommand::Stop));
                }
                let left = r
                    .duration
                    .map(|d| format!(" of {:.0} s", d.as_secs_f64()))
                    .unwrap_or_default();
                ui.label(format!(
                    "Recording at {}: {:.1} s{left}, {} samples",
                    r.point,
                    r.elapsed_s(now),
                    r.recorded
                ));
            }
        }
        let next = egui::Button::new("Next point")
            .shortcut_text(shortcut(crate::app::UiCommand::RecordNext));
        if named(ui.add_enabled(live.is_running(), next), "Next point")
            .on_hover_text(
                "Stop, and record at the next point in the Points table (move the tag there first)",
            )
            .clicked()
        {
            v.commands
                .push(AppCommand::Capture(CaptureCommand::RecordNext));
        }
    });
    ui.separator();
    // Per sensor.
    if rec.sensors().is_empty() {
        ui.weak("No samples yet.");
        return;
    }
    egui::ScrollArea::vertical()
        .max_height(220.0)
        .show(ui, |ui| {
            egui::Grid::new("capture-sensors")
                .striped(true)
                .num_columns(6)
                .show(ui, |ui| {
                    for h in ["Sensor", "Rate", "Received", "Recorded", "Last az, el", ""] {
                        ui.strong(h);
                    }
                    ui.end_row();
                    for (id, feed) in rec.sensors() {
                        ui.label(id);
                        ui.label(format!("{:.1} /s", feed.rate_hz(now)));
                        ui.label(feed.received.to_string());
                        ui.label(feed.recorded.to_string());
                        ui.label(format!(
                            "{:+.1}°, {:+.1}°",
                            feed.last_rad.0.to_degrees(),
                            feed.last_rad.1.to_degrees()
                        ));
                        if feed.in_project {
                            let quiet = now.saturating_duration_since(feed.last_at).as_secs_f64();
                            if quiet > 2.0 {
                                ui.weak(format!("silent {quiet:.0} s"));
                            } else {
                                ui.label("");
                            }
                        } else {
                            ui.colored_label(ui.visuals().warn_fg_color, "not in the project");
                        }
                        ui.end_row();
                    }
                });
        });
}
