//! A workspace map (the lecture's section 3.2.1): a plane through the robot divided into
//! square cells, each marked reachable (the TCP can be there with at least one orientation)
//! or dexterous (with every orientation tried), with the robot's zero pose drawn on top.
//! How the cells were classified is the caller's business (sampled IK and FK in
//! `robosim workspace`); this file only draws them.
//!
//! Cells are merged into horizontal runs, one `<rect class="reachable|dexterous">` each; the
//! plot area is `<rect class="plot-area">` with the plane coordinates of its edges
//! (`data-t0`/`data-t1` left/right, `data-v0`/`data-v1` bottom/top, metres).

use super::canvas::{Anchor, Canvas, Color, Style, P2};
use super::plot::{nice_ticks, tick_label};
use super::PictureError;
use crate::math::{Real, Vec3};

/// The plane of a workspace map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// The x–z plane (seen from −y), at a given y.
    Xz,
    /// The x–y plane (seen from above), at a given z.
    Xy,
}

impl Plane {
    pub fn parse(s: &str) -> Result<Plane, PictureError> {
        match s {
            "xz" => Ok(Plane::Xz),
            "xy" => Ok(Plane::Xy),
            other => Err(PictureError::UnknownPlane(other.to_string())),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Plane::Xz => "xz",
            Plane::Xy => "xy",
        }
    }

    /// The world point at plane coordinates `(u, v)` on the plane at `offset`.
    pub fn point(self, u: Real, v: Real, offset: Real) -> Vec3 {
        match self {
            Plane::Xz => Vec3::new(u, offset, v),
            Plane::Xy => Vec3::new(u, v, offset),
        }
    }

    /// Plane coordinates `(u, v)` of a world point.
    pub fn coords(self, p: &Vec3) -> (Real, Real) {
        match self {
            Plane::Xz => (p.x, p.z),
            Plane::Xy => (p.x, p.y),
        }
    }

    /// Axis names (u, v, normal).
    pub fn axes(self) -> (&'static str, &'static str, &'static str) {
        match self {
            Plane::Xz => ("x", "z", "y"),
            Plane::Xy => ("x", "y", "z"),
        }
    }
}

/// Cell classes of a [`WorkspaceMap`].
pub const OUTSIDE: u8 = 0;
pub const REACHABLE: u8 = 1;
pub const DEXTEROUS: u8 = 2;

/// A classified grid on a plane, and what to draw on top of it.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceMap {
    pub robot: String,
    pub plane: Plane,
    /// Where the plane lies along its normal (m).
    pub offset: Real,
    /// Plane coordinates of the grid's lower-left corner (m) and the cell edge (m).
    pub origin: (Real, Real),
    pub cell: Real,
    pub cols: usize,
    pub rows: usize,
    /// `rows × cols` classes, row 0 at the bottom: [`OUTSIDE`], [`REACHABLE`], [`DEXTEROUS`].
    pub cells: Vec<u8>,
    /// The zero pose's skeleton (base, link-frame origins, flange, TCP) in the world.
    pub zero_pose: Vec<Vec3>,
    /// Circles known in closed form (centre u, v; radius; label), drawn dashed.
    pub rings: Vec<((Real, Real), Real, String)>,
    /// How the cells were found (shown under the title).
    pub method: String,
}

const REACH: Color = Color(158, 202, 225);
const DEXT: Color = Color(33, 113, 181);
const TEXT: Color = Color(40, 40, 40);
const GRID: Color = Color(225, 225, 225);
const SKELETON: Color = Color(52, 73, 94);
const RING: Color = Color(200, 40, 40);

/// Draws the map.
pub fn draw_workspace(map: &WorkspaceMap) -> Result<Canvas, PictureError> {
    if map.cells.len() != map.cols * map.rows || map.cols == 0 || map.rows == 0 {
        return Err(PictureError::NoData(format!(
            "workspace grid of {} cells for {} × {}",
            map.cells.len(),
            map.cols,
            map.rows
        )));
    }
    let (width, height) = (820.0, 800.0);
    let (left, top, size) = (80.0, 90.0, 640.0);
    let mut c = Canvas::new(width as u32, height as u32);
    let (un, vn, nn) = map.plane.axes();
    c.text(
        [14.0, 22.0],
        format!(
            "{} — workspace in the {}{} plane at {nn} = {:.3} m",
            map.robot, un, vn, map.offset
        ),
        15.0,
        Anchor::Start,
        TEXT,
    )
    .class("title");
    c.text([14.0, 40.0], map.method.clone(), 11.0, Anchor::Start, TEXT);
    // Legend.
    let legend: [(Color, &str); 2] = [
        (REACH, "reachable (at least one orientation)"),
        (DEXT, "dexterous (every orientation tried)"),
    ];
    for (k, (col, label)) in legend.iter().enumerate() {
        let x = 14.0 + k as Real * 300.0;
        c.rect(x, 50.0, 14.0, 14.0, Style::fill(*col));
        c.text([x + 20.0, 61.0], *label, 11.0, Anchor::Start, TEXT);
    }
    c.line([620.0, 57.0], [650.0, 57.0], Style::stroke(SKELETON, 4.0));
    c.text([656.0, 61.0], "zero pose", 11.0, Anchor::Start, TEXT);

    // Equal aspect: the larger grid side fills the square.
    let (gw, gh) = (map.cols as Real * map.cell, map.rows as Real * map.cell);
    let span = gw.max(gh);
    let (u0, v0) = (
        map.origin.0 - (span - gw) / 2.0,
        map.origin.1 - (span - gh) / 2.0,
    );
    let s = size / span;
    let px = |u: Real, v: Real| -> P2 { [left + (u - u0) * s, top + size - (v - v0) * s] };

    let ut = nice_ticks(u0, u0 + span, 7);
    let vt = nice_ticks(v0, v0 + span, 7);
    for &u in &ut {
        let x = px(u, v0)[0];
        c.line([x, top], [x, top + size], Style::stroke(GRID, 1.0));
        c.text(
            [x, top + size + 14.0],
            tick_label(u, &ut),
            10.0,
            Anchor::Middle,
            TEXT,
        );
    }
    for &v in &vt {
        let y = px(u0, v)[1];
        c.line([left, y], [left + size, y], Style::stroke(GRID, 1.0));
        c.text(
            [left - 5.0, y + 3.5],
            tick_label(v, &vt),
            10.0,
            Anchor::End,
            TEXT,
        );
    }

    for row in 0..map.rows {
        let mut col = 0;
        while col < map.cols {
            let class = map.cells[row * map.cols + col];
            let start = col;
            while col < map.cols && map.cells[row * map.cols + col] == class {
                col += 1;
            }
            if class == OUTSIDE {
                continue;
            }
            let (color, name) = if class == DEXTEROUS {
                (DEXT, "dexterous")
            } else {
                (REACH, "reachable")
            };
            let a = px(
                map.origin.0 + start as Real * map.cell,
                map.origin.1 + (row + 1) as Real * map.cell,
            );
            let b = px(
                map.origin.0 + col as Real * map.cell,
                map.origin.1 + row as Real * map.cell,
            );
            c.rect(a[0], a[1], b[0] - a[0], b[1] - a[1], Style::fill(color))
                .class(name);
        }
    }

    for ((cu, cv), r, label) in &map.rings {
        let q = px(*cu, *cv);
        c.circle(q, r * s, Style::stroke(RING, 1.2).dashed(&[6.0, 4.0]))
            .class("ring")
            .data("radius", r)
            .data("label", label);
    }

    let bones: Vec<P2> = map
        .zero_pose
        .iter()
        .map(|p| {
            let (u, v) = map.plane.coords(p);
            px(u, v)
        })
        .collect();
    if !bones.is_empty() {
        c.polyline(bones.clone(), Style::stroke(SKELETON, 4.0))
            .class("skeleton");
        for q in &bones {
            c.circle(*q, 3.5, Style::filled(Color(255, 212, 0), SKELETON, 1.0))
                .class("frame");
        }
    }

    c.rect(
        left,
        top,
        size,
        size,
        Style::stroke(Color(150, 150, 150), 1.0),
    )
    .class("plot-area")
    .data("t0", u0)
    .data("t1", u0 + span)
    .data("v0", v0)
    .data("v1", v0 + span);
    c.axis_titles(
        left,
        top,
        size,
        size,
        46.0,
        &format!("{un} (m)"),
        &format!("{vn} (m)"),
        TEXT,
    );
    Ok(c)
}
