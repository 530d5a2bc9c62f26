//! Plots of a trajectory: joint position, velocity and acceleration against time (one row per
//! joint, as the Robotics Toolbox's `qplot` draws one curve per joint), the TCP speed against
//! time, and the TCP path in three views.
//!
//! * **Units** on the axes: revolute joints in degrees (°, °/s, °/s²), prismatic ones in
//!   millimetres; the TCP speed in m/s; paths in metres.
//! * **Limits**: the joint's position limits, and ± its velocity and acceleration limits, as
//!   dashed lines at the values given (class `limit`, `data-value` in the axis unit); the
//!   value axis always includes them, so a move's distance to its limit can be seen.
//! * **Moves**: a dashed vertical line at each move's start, labelled with its command and
//!   script line.
//! * **Long recordings** are decimated so that peaks survive: when a series has more than two
//!   samples per pixel column, each column keeps its minimum and its maximum sample (in time
//!   order) — [`decimate_min_max`]. Every plotted point is a recorded sample. A path keeps
//!   every sample farther than half a pixel from the last one kept, so the drawn line passes
//!   within half a pixel of every sample.
//!
//! Each panel's plot area is a `<rect class="plot-area">` with its data ranges
//! (`data-t0`/`data-t1` left/right, `data-v0`/`data-v1` bottom/top); each curve a
//! `<polyline class="series">` with `data-joint` and `data-quantity`.

use super::canvas::{Anchor, Canvas, Color, Style, P2};
use super::font::text_width;
use super::PictureError;
use crate::math::{Real, Vec3};

/// One joint's samples and limits (SI: rad or m, per second, per second squared). The three
/// sample vectors have one value per entry of [`Trajectory::time`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointSeries {
    pub name: String,
    pub revolute: bool,
    /// Position limits (min, max).
    pub limits: Option<(Real, Real)>,
    pub max_velocity: Option<Real>,
    pub max_acceleration: Option<Real>,
    pub position: Vec<Real>,
    pub velocity: Vec<Real>,
    pub acceleration: Vec<Real>,
}

/// The start of a move: its time (s) and a label such as `PTP line 12`.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveMark {
    pub time: Real,
    pub label: String,
}

/// A sphere drawn on the path views (an approximate-positioning zone), metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Zone {
    pub centre: Vec3,
    pub radius: Real,
    pub label: String,
}

/// Everything a trajectory plot shows, as plain samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// Shown above the plot (robot, program).
    pub title: String,
    /// Sample times of the joint series (s), increasing.
    pub time: Vec<Real>,
    pub joints: Vec<JointSeries>,
    /// Sample times of the TCP (s).
    pub tcp_time: Vec<Real>,
    /// TCP positions (m), one per `tcp_time`.
    pub tcp_position: Vec<Vec3>,
    /// TCP speed (m/s), one per `tcp_time`.
    pub tcp_speed: Vec<Real>,
    /// The frame the TCP positions are in (`world`, `base`).
    pub frame: String,
    pub moves: Vec<MoveMark>,
    /// Taught points (name, TCP position in `frame`).
    pub points: Vec<(String, Vec3)>,
    pub zones: Vec<Zone>,
}

/// Which plot of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotKind {
    Joints,
    Tcp,
    Path,
}

impl PlotKind {
    pub fn parse(s: &str) -> Result<PlotKind, PictureError> {
        match s {
            "joints" => Ok(PlotKind::Joints),
            "tcp" => Ok(PlotKind::Tcp),
            "path" => Ok(PlotKind::Path),
            other => Err(PictureError::UnknownPlot(other.to_string())),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            PlotKind::Joints => "joints",
            PlotKind::Tcp => "tcp",
            PlotKind::Path => "path",
        }
    }

    /// The plot of `t`.
    pub fn plot(self, t: &Trajectory) -> Result<Canvas, PictureError> {
        match self {
            PlotKind::Joints => plot_joints(t),
            PlotKind::Tcp => plot_tcp_speed(t),
            PlotKind::Path => plot_path(t),
        }
    }
}

const GRID: Color = Color(232, 232, 232);
const FRAME: Color = Color(150, 150, 150);
const TEXT: Color = Color(40, 40, 40);
const LIMIT: Color = Color(200, 40, 40);
const MOVE: Color = Color(120, 120, 160);
const CURVE: Color = Color(31, 119, 180);
const POINT: Color = Color(0, 150, 120);
const ZONE: Color = Color(230, 150, 30);
/// Least distance (px) between two move labels: a 9 px text rotated by 45°.
const MOVE_LABEL_GAP: Real = 12.0;

/// Tick positions covering `[lo, hi]`: multiples of 1, 2 or 5 × 10^k, about `n` of them.
pub fn nice_ticks(lo: Real, hi: Real, n: usize) -> Vec<Real> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let step = nice_step((hi - lo) / n.max(1) as Real);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as Real * step).collect()
}

fn nice_step(raw: Real) -> Real {
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// A tick label with as many decimals as the tick spacing needs.
pub fn tick_label(v: Real, ticks: &[Real]) -> String {
    let step = if ticks.len() > 1 {
        (ticks[1] - ticks[0]).abs()
    } else {
        1.0
    };
    let decimals = if step > 0.0 {
        (-step.log10().floor()).max(0.0) as usize
    } else {
        0
    };
    let s = format!("{:.*}", decimals, v);
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// Indices of the samples to draw of the series `(t[i], y[i])` across `columns` pixel
/// columns spanning `[t0, t1]`. Up to two samples per column: all of them. Beyond: per column
/// its minimum and its maximum sample, in time order, so every peak survives. Samples with a
/// non-finite value are skipped.
pub fn decimate_min_max(t: &[Real], y: &[Real], t0: Real, t1: Real, columns: usize) -> Vec<usize> {
    let n = t.len().min(y.len());
    let finite = |i: &usize| t[*i].is_finite() && y[*i].is_finite();
    if n <= 2 * columns.max(1) || t1 <= t0 {
        return (0..n).filter(finite).collect();
    }
    let cols = columns.max(1);
    let width = (t1 - t0) / cols as Real;
    let mut out = Vec::with_capacity(2 * cols + 2);
    let mut current: Option<(usize, usize, usize)> = None; // (column, argmin, argmax)
    let flush = |c: Option<(usize, usize, usize)>, out: &mut Vec<usize>| {
        if let Some((_, lo, hi)) = c {
            if lo == hi {
                out.push(lo);
            } else {
                out.push(lo.min(hi));
                out.push(lo.max(hi));
            }
        }
    };
    for i in (0..n).filter(finite) {
        let col = (((t[i] - t0) / width).floor().max(0.0) as usize).min(cols - 1);
        match &mut current {
            Some((c, lo, hi)) if *c == col => {
                if y[i] < y[*lo] {
                    *lo = i;
                }
                if y[i] > y[*hi] {
                    *hi = i;
                }
            }
            _ => {
                flush(current.take(), &mut out);
                current = Some((col, i, i));
            }
        }
    }
    flush(current, &mut out);
    out
}

/// A rectangle of the canvas showing data ranges `t` (left → right) and `v` (bottom → top).
#[derive(Debug, Clone, Copy)]
struct Panel {
    x: Real,
    y: Real,
    w: Real,
    h: Real,
    t: (Real, Real),
    v: (Real, Real),
}

impl Panel {
    fn px(&self, t: Real, v: Real) -> P2 {
        [
            self.x + (t - self.t.0) / (self.t.1 - self.t.0) * self.w,
            self.y + self.h - (v - self.v.0) / (self.v.1 - self.v.0) * self.h,
        ]
    }

    /// Frame, grid, ticks and labels; `x_labels` prints the horizontal tick values.
    fn axes(&self, c: &mut Canvas, x_labels: bool, y_title: Option<&str>) -> Vec<Real> {
        let xt = nice_ticks(self.t.0, self.t.1, (self.w / 70.0).max(3.0) as usize);
        let yt = nice_ticks(self.v.0, self.v.1, (self.h / 25.0).max(4.0) as usize);
        for &t in &xt {
            let p = self.px(t, self.v.0);
            c.line(
                [p[0], self.y],
                [p[0], self.y + self.h],
                Style::stroke(GRID, 1.0),
            );
            if x_labels {
                c.text(
                    [p[0], self.y + self.h + 13.0],
                    tick_label(t, &xt),
                    10.0,
                    Anchor::Middle,
                    TEXT,
                );
            }
        }
        for &v in &yt {
            let p = self.px(self.t.0, v);
            c.line(
                [self.x, p[1]],
                [self.x + self.w, p[1]],
                Style::stroke(GRID, 1.0),
            );
            c.text(
                [self.x - 4.0, p[1] + 3.5],
                tick_label(v, &yt),
                10.0,
                Anchor::End,
                TEXT,
            );
        }
        if let Some(title) = y_title {
            let lw = yt
                .iter()
                .map(|v| text_width(&tick_label(*v, &yt), 10.0))
                .fold(0.0, Real::max);
            c.text(
                [self.x - lw - 10.0, self.y + self.h / 2.0],
                title,
                11.0,
                Anchor::Middle,
                TEXT,
            )
            .rotated(-90.0);
        }
        xt
    }

    fn frame<'c>(&self, c: &'c mut Canvas) -> &'c mut super::canvas::Item {
        c.rect(self.x, self.y, self.w, self.h, Style::stroke(FRAME, 1.0))
            .class("plot-area")
            .data("t0", self.t.0)
            .data("t1", self.t.1)
            .data("v0", self.v.0)
            .data("v1", self.v.1)
    }
}

/// `[lo, hi]` of finite values, widened by 5 % (a flat series gets ±1 or ±5 %).
fn range_of(values: impl Iterator<Item = Real>) -> Option<(Real, Real)> {
    let (mut lo, mut hi) = (Real::INFINITY, Real::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 1e-9 {
            lo.abs() * 0.05
        } else {
            1.0
        };
        return Some((lo - d, hi + d));
    }
    let pad = (hi - lo) * 0.05;
    Some((lo - pad, hi + pad))
}

fn time_range(t: &[Real]) -> Option<(Real, Real)> {
    let lo = t.iter().copied().find(|v| v.is_finite())?;
    let hi = t.iter().rev().copied().find(|v| v.is_finite())?;
    Some(if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    })
}

fn series<'c>(
    c: &'c mut Canvas,
    p: &Panel,
    t: &[Real],
    y: &[Real],
    scale: Real,
    color: Color,
) -> &'c mut super::canvas::Item {
    let scaled: Vec<Real> = y.iter().map(|v| v * scale).collect();
    let idx = decimate_min_max(t, &scaled, p.t.0, p.t.1, p.w.round() as usize);
    let pts: Vec<P2> = idx.iter().map(|&i| p.px(t[i], scaled[i])).collect();
    c.polyline(pts, Style::stroke(color, 1.3)).class("series")
}

fn title(c: &mut Canvas, text: &str, sub: &str) {
    c.text([12.0, 20.0], text, 14.0, Anchor::Start, TEXT)
        .class("title");
    if !sub.is_empty() {
        c.text([12.0, 36.0], sub, 11.0, Anchor::Start, TEXT);
    }
}

/// A dashed line at each move's start; with `labels`, the command and line beside it, left
/// out where it would overlap the previous label (its line stays). A start less than half a
/// pixel after the last line drawn is covered by that line and draws none: an hour of short
/// moves would otherwise be tens of thousands of lines on a plot a few hundred pixels wide.
fn move_lines(c: &mut Canvas, p: &Panel, moves: &[MoveMark], labels: bool) {
    let mut last_label = Real::NEG_INFINITY;
    let mut last_line = Real::NEG_INFINITY;
    for m in moves.iter().filter(|m| m.time >= p.t.0 && m.time <= p.t.1) {
        let x = p.px(m.time, 0.0)[0];
        if x - last_line < 0.5 {
            continue;
        }
        last_line = x;
        let labels = labels && x - last_label >= MOVE_LABEL_GAP;
        if labels {
            last_label = x;
        }
        c.line(
            [x, p.y],
            [x, p.y + p.h],
            Style::stroke(MOVE, 0.8).dashed(&[3.0, 3.0]),
        )
        .class("move")
        .data("time", m.time);
        if labels {
            c.text(
                [x + 3.0, p.y - 4.0],
                m.label.clone(),
                9.0,
                Anchor::Start,
                MOVE,
            )
            .rotated(-45.0);
        }
    }
}

/// Joint position, velocity and acceleration against time: one row per joint, one column per
/// quantity, limits dashed, move starts marked.
pub fn plot_joints(tr: &Trajectory) -> Result<Canvas, PictureError> {
    let n = tr.time.len();
    if tr.joints.is_empty() || n == 0 {
        return Err(PictureError::NoData("no joint states".into()));
    }
    if let Some(j) = tr
        .joints
        .iter()
        .find(|j| j.position.len() != n || j.velocity.len() != n || j.acceleration.len() != n)
    {
        return Err(PictureError::NoData(format!(
            "joint {} has {} positions, {} velocities, {} accelerations for {n} times",
            j.name,
            j.position.len(),
            j.velocity.len(),
            j.acceleration.len()
        )));
    }
    let (t0, t1) =
        time_range(&tr.time).ok_or_else(|| PictureError::NoData("no sample time".into()))?;
    let (width, row_h, top, bottom) = (1200.0, 135.0, 130.0, 45.0);
    let height = top + row_h * tr.joints.len() as Real + bottom;
    let mut c = Canvas::new(width as u32, height as u32);
    title(
        &mut c,
        &tr.title,
        &format!(
            "joint position, velocity and acceleration against time; limits dashed; {} samples over {:.3} s",
            n,
            t1 - t0
        ),
    );
    let col_w = (width - 20.0) / 3.0;
    let names = ["position", "velocity", "acceleration"];
    for (r, j) in tr.joints.iter().enumerate() {
        let (unit, scale) = if j.revolute {
            ("°", 180.0 / std::f64::consts::PI)
        } else {
            ("mm", 1000.0)
        };
        let units = [unit.to_string(), format!("{unit}/s"), format!("{unit}/s²")];
        let limits: [Vec<Real>; 3] = [
            j.limits.map(|(a, b)| vec![a, b]).unwrap_or_default(),
            j.max_velocity.map(|v| vec![-v, v]).unwrap_or_default(),
            j.max_acceleration.map(|v| vec![-v, v]).unwrap_or_default(),
        ];
        let data = [&j.position, &j.velocity, &j.acceleration];
        for k in 0..3 {
            let v = range_of(data[k].iter().chain(limits[k].iter()).map(|x| x * scale))
                .unwrap_or((-1.0, 1.0));
            let p = Panel {
                x: 10.0 + col_w * k as Real + 62.0,
                y: top + row_h * r as Real + 8.0,
                w: col_w - 62.0 - 12.0,
                h: row_h - 26.0,
                t: (t0, t1),
                v,
            };
            let last = r + 1 == tr.joints.len();
            p.axes(&mut c, last, Some(&format!("{} ({})", j.name, units[k])));
            if r == 0 {
                c.text(
                    [p.x + p.w / 2.0, top - 72.0],
                    names[k],
                    12.0,
                    Anchor::Middle,
                    TEXT,
                );
            }
            if last {
                c.text(
                    [p.x + p.w / 2.0, p.y + p.h + 28.0],
                    "time (s)",
                    11.0,
                    Anchor::Middle,
                    TEXT,
                );
            }
            move_lines(&mut c, &p, &tr.moves, r == 0);
            for &l in &limits[k] {
                let y = p.px(t0, l * scale)[1];
                c.line(
                    [p.x, y],
                    [p.x + p.w, y],
                    Style::stroke(LIMIT, 1.0).dashed(&[6.0, 4.0]),
                )
                .class("limit")
                .data("joint", &j.name)
                .data("quantity", names[k])
                .data("value", l * scale);
            }
            series(&mut c, &p, &tr.time, data[k], scale, CURVE)
                .data("joint", &j.name)
                .data("quantity", names[k])
                .data("unit", &units[k]);
            p.frame(&mut c)
                .data("joint", &j.name)
                .data("quantity", names[k]);
        }
    }
    Ok(c)
}

/// The TCP speed against time, move starts marked.
pub fn plot_tcp_speed(tr: &Trajectory) -> Result<Canvas, PictureError> {
    if tr.tcp_time.is_empty() || tr.tcp_speed.len() != tr.tcp_time.len() {
        return Err(PictureError::NoData("no TCP speeds".into()));
    }
    let (t0, t1) =
        time_range(&tr.tcp_time).ok_or_else(|| PictureError::NoData("no sample time".into()))?;
    let mut c = Canvas::new(1000, 420);
    title(
        &mut c,
        &tr.title,
        &format!(
            "TCP speed against time; {} samples over {:.3} s",
            tr.tcp_time.len(),
            t1 - t0
        ),
    );
    let v = range_of(tr.tcp_speed.iter().copied().chain([0.0])).unwrap_or((0.0, 1.0));
    let p = Panel {
        x: 80.0,
        y: 110.0,
        w: 890.0,
        h: 250.0,
        t: (t0, t1),
        v,
    };
    p.axes(&mut c, true, Some("TCP speed (m/s)"));
    c.text(
        [p.x + p.w / 2.0, p.y + p.h + 30.0],
        "time (s)",
        11.0,
        Anchor::Middle,
        TEXT,
    );
    move_lines(&mut c, &p, &tr.moves, true);
    series(&mut c, &p, &tr.tcp_time, &tr.tcp_speed, 1.0, CURVE).data("quantity", "tcp-speed");
    p.frame(&mut c).data("quantity", "tcp-speed");
    Ok(c)
}

/// The TCP path from above (x–y), the front (x–z) and the side (y–z), one scale in all three,
/// with taught points and zones.
pub fn plot_path(tr: &Trajectory) -> Result<Canvas, PictureError> {
    if tr.tcp_position.is_empty() {
        return Err(PictureError::NoData("no TCP positions".into()));
    }
    let all = || {
        tr.tcp_position
            .iter()
            .copied()
            .chain(tr.points.iter().map(|p| p.1))
            .filter(|p| p.iter().all(|c| c.is_finite()))
    };
    let mut lo = Vec3::repeat(Real::INFINITY);
    let mut hi = Vec3::repeat(Real::NEG_INFINITY);
    for p in all() {
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    }
    for z in &tr.zones {
        lo = lo.inf(&(z.centre - Vec3::repeat(z.radius)));
        hi = hi.sup(&(z.centre + Vec3::repeat(z.radius)));
    }
    if lo.x > hi.x {
        return Err(PictureError::NoData("no finite TCP position".into()));
    }
    // One scale for all three views: the largest extent fills a panel.
    let extent = (hi - lo).max().max(1e-3) * 1.1;
    let centre = (lo + hi) / 2.0;
    let (pw, top) = (360.0, 80.0);
    let mut c = Canvas::new((3.0 * (pw + 80.0) + 20.0) as u32, (top + pw + 60.0) as u32);
    title(
        &mut c,
        &tr.title,
        &format!(
            "TCP path in the {} frame (m); {} samples, {} taught points",
            if tr.frame.is_empty() {
                "world"
            } else {
                &tr.frame
            },
            tr.tcp_position.len(),
            tr.points.len()
        ),
    );
    let views: [(&str, usize, usize); 3] = [("top", 0, 1), ("front", 0, 2), ("side", 1, 2)];
    for (k, (name, a, b)) in views.iter().enumerate() {
        let p = Panel {
            x: 20.0 + k as Real * (pw + 80.0) + 60.0,
            y: top,
            w: pw,
            h: pw,
            t: (centre[*a] - extent / 2.0, centre[*a] + extent / 2.0),
            v: (centre[*b] - extent / 2.0, centre[*b] + extent / 2.0),
        };
        let axis = ["x", "y", "z"];
        p.axes(&mut c, true, Some(&format!("{} (m)", axis[*b])));
        c.text(
            [p.x + p.w / 2.0, p.y + p.h + 30.0],
            format!("{} (m) — {name} view", axis[*a]),
            11.0,
            Anchor::Middle,
            TEXT,
        );
        for z in &tr.zones {
            let q = p.px(z.centre[*a], z.centre[*b]);
            c.circle(
                q,
                z.radius / extent * pw,
                Style::filled(ZONE, ZONE, 1.0).fill_opacity(0.15),
            )
            .class("zone")
            .data("label", &z.label);
        }
        let mut pts: Vec<P2> = Vec::new();
        for pos in &tr.tcp_position {
            let q = p.px(pos[*a], pos[*b]);
            if !(q[0].is_finite() && q[1].is_finite()) {
                continue;
            }
            match pts.last() {
                Some(l) if (l[0] - q[0]).hypot(l[1] - q[1]) < 0.5 => {}
                _ => pts.push(q),
            }
        }
        if let (Some(first), Some(last)) = (tr.tcp_position.first(), tr.tcp_position.last()) {
            let lq = p.px(last[*a], last[*b]);
            if pts.last() != Some(&lq) {
                pts.push(lq);
            }
            c.polyline(pts, Style::stroke(CURVE, 1.3))
                .class("series")
                .data("quantity", "path")
                .data("view", name);
            c.circle(
                p.px(first[*a], first[*b]),
                3.5,
                Style::filled(Color::WHITE, CURVE, 1.5),
            )
            .class("path-start");
        }
        for (label, pos) in &tr.points {
            let q = p.px(pos[*a], pos[*b]);
            c.circle(q, 3.0, Style::fill(POINT))
                .class("point")
                .data("name", label);
            c.text(
                [q[0] + 5.0, q[1] - 4.0],
                label.clone(),
                10.0,
                Anchor::Start,
                POINT,
            );
        }
        p.frame(&mut c).data("view", name);
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_numbers_inside_the_range() {
        assert_eq!(
            nice_ticks(0.0, 10.0, 5),
            vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
        );
        // A range of 0.55 in about 5 steps: 0.11 rounds up to a step of 0.2.
        let t = nice_ticks(-0.13, 0.42, 5);
        assert_eq!(t.len(), 3);
        assert!(
            t.iter()
                .zip([0.0, 0.2, 0.4])
                .all(|(a, b)| (a - b).abs() < 1e-12),
            "{t:?}"
        );
        assert_eq!(tick_label(0.30000000000000004, &t), "0.3");
        assert_eq!(tick_label(-0.0, &[0.0, 1.0]), "0");
    }

    #[test]
    fn an_hour_of_short_moves_draws_at_most_one_move_line_per_half_pixel() {
        let time: Vec<Real> = (0..3601).map(Real::from).collect();
        let tr = Trajectory {
            tcp_speed: vec![0.1; time.len()],
            tcp_position: vec![Vec3::zeros(); time.len()],
            tcp_time: time.clone(),
            time,
            // A move every 36 ms: 100 000 starts.
            moves: (0..100_000)
                .map(|i| MoveMark {
                    time: i as Real * 0.036,
                    label: format!("LIN line {i}"),
                })
                .collect(),
            ..Trajectory::default()
        };
        let c = plot_tcp_speed(&tr).unwrap();
        let xs: Vec<Real> = c
            .items
            .iter()
            .filter(|i| i.class.as_deref() == Some("move"))
            .map(|i| match &i.prim {
                super::super::canvas::Prim::Line { a, .. } => a[0],
                _ => panic!("a move mark is a line"),
            })
            .collect();
        // Lines at least half a pixel apart, so no more than two per pixel of the plot's width.
        assert!(xs.len() <= 2 * c.width as usize, "{} lines", xs.len());
        assert!(xs.windows(2).all(|w| w[1] - w[0] >= 0.5));
        // Still a line in nearly every pixel column the moves cover.
        assert!(
            xs.len() as Real > 0.9 * (xs[xs.len() - 1] - xs[0]),
            "{} lines",
            xs.len()
        );
    }

    #[test]
    fn decimation_keeps_every_columns_extremes() {
        let t: Vec<Real> = (0..10_000).map(|i| i as Real * 0.001).collect();
        let mut y: Vec<Real> = t.iter().map(|x| (x * 3.0).sin()).collect();
        y[4321] = 50.0; // a one-sample spike
        y[7000] = -50.0;
        let idx = decimate_min_max(&t, &y, 0.0, 10.0, 100);
        assert!(idx.len() <= 200);
        assert!(idx.contains(&4321) && idx.contains(&7000));
        assert!(idx.windows(2).all(|w| w[0] < w[1]), "time order");
        // Few samples: all of them.
        assert_eq!(
            decimate_min_max(&t[..50], &y[..50], 0.0, 0.05, 100).len(),
            50
        );
    }
}
