//! Views and the orthographic projection from the world (metres) to pixels.
//!
//! | view    | looks from  | screen right | screen up      |
//! |---------|-------------|--------------|----------------|
//! | `front` | −y          | +x           | +z             |
//! | `side`  | +x          | +y           | +z             |
//! | `top`   | +z          | +x           | +y             |
//! | `iso`   | (1, −1, 1)  | (1, 1, 0)/√2 | (−1, 1, 2)/√6  |
//!
//! `front` and `side` are the views of the lecture's skeleton figures (x–z and y–z planes);
//! `iso` is the isometric view from the front right, between the two, as CAD programs show
//! a part (the Robotics Toolbox's default view is a similar oblique one). The projection
//! is orthographic with one scale for both screen axes, so lengths along the screen are
//! true to scale and circles stay round.

use super::PictureError;
use crate::math::{Real, Vec3};

/// One of the four views of a drawing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    Iso,
    Front,
    Side,
    Top,
}

impl View {
    pub const ALL: [View; 4] = [View::Iso, View::Front, View::Side, View::Top];

    pub fn parse(s: &str) -> Result<View, PictureError> {
        match s {
            "iso" => Ok(View::Iso),
            "front" => Ok(View::Front),
            "side" => Ok(View::Side),
            "top" => Ok(View::Top),
            other => Err(PictureError::UnknownView(other.to_string())),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            View::Iso => "iso",
            View::Front => "front",
            View::Side => "side",
            View::Top => "top",
        }
    }

    /// Unit vectors (screen right, screen up, towards the viewer) in world coordinates.
    pub fn axes(self) -> (Vec3, Vec3, Vec3) {
        match self {
            View::Front => (Vec3::x(), Vec3::z(), -Vec3::y()),
            View::Side => (Vec3::y(), Vec3::z(), Vec3::x()),
            View::Top => (Vec3::x(), Vec3::y(), Vec3::z()),
            View::Iso => (
                Vec3::new(1.0, 1.0, 0.0) / 2f64.sqrt(),
                Vec3::new(-1.0, 1.0, 2.0) / 6f64.sqrt(),
                Vec3::new(1.0, -1.0, 1.0) / 3f64.sqrt(),
            ),
        }
    }

    /// Names of the world axes along screen right and up (for axis titles), or `None` for
    /// the oblique view.
    pub fn axis_names(self) -> Option<(&'static str, &'static str)> {
        match self {
            View::Front => Some(("x", "z")),
            View::Side => Some(("y", "z")),
            View::Top => Some(("x", "y")),
            View::Iso => None,
        }
    }
}

/// World → pixel: `px = ox + s·(right·p)`, `py = oy − s·(up·p)`; depth `toward·p` (larger is
/// nearer the viewer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    pub right: Vec3,
    pub up: Vec3,
    pub toward: Vec3,
    /// Pixels per metre.
    pub scale: Real,
    pub offset: [Real; 2],
}

impl Projection {
    /// The projection of `view` that fits the points `pts` into the pixel box
    /// `[x0, x0 + w] × [y0, y0 + h]`, centred, with one scale.
    pub fn fit(view: View, pts: &[Vec3], x0: Real, y0: Real, w: Real, h: Real) -> Projection {
        let (right, up, toward) = view.axes();
        let (mut umin, mut umax, mut vmin, mut vmax) = (
            Real::INFINITY,
            Real::NEG_INFINITY,
            Real::INFINITY,
            Real::NEG_INFINITY,
        );
        for p in pts.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
            let (u, v) = (right.dot(p), up.dot(p));
            umin = umin.min(u);
            umax = umax.max(u);
            vmin = vmin.min(v);
            vmax = vmax.max(v);
        }
        if umin > umax {
            (umin, umax, vmin, vmax) = (-1.0, 1.0, -1.0, 1.0);
        }
        let du = (umax - umin).max(1e-3);
        let dv = (vmax - vmin).max(1e-3);
        let scale = (w / du).min(h / dv);
        let (uc, vc) = ((umin + umax) / 2.0, (vmin + vmax) / 2.0);
        Projection {
            right,
            up,
            toward,
            scale,
            offset: [x0 + w / 2.0 - scale * uc, y0 + h / 2.0 + scale * vc],
        }
    }

    /// Pixel position of a world point.
    pub fn px(&self, p: &Vec3) -> [Real; 2] {
        [
            self.offset[0] + self.scale * self.right.dot(p),
            self.offset[1] - self.scale * self.up.dot(p),
        ]
    }

    /// Depth of a world point (larger is nearer the viewer).
    pub fn depth(&self, p: &Vec3) -> Real {
        self.toward.dot(p)
    }

    /// The world coordinate along screen right of pixel column `x`.
    pub fn u_of(&self, x: Real) -> Real {
        (x - self.offset[0]) / self.scale
    }

    /// The world coordinate along screen up of pixel row `y`.
    pub fn v_of(&self, y: Real) -> Real {
        (self.offset[1] - y) / self.scale
    }

    /// The affine map as 8 numbers, row-major: `px = m0·x + m1·y + m2·z + m3`,
    /// `py = m4·x + m5·y + m6·z + m7` (the SVG's `data-world-to-pixel`).
    pub fn matrix(&self) -> [Real; 8] {
        let s = self.scale;
        [
            s * self.right.x,
            s * self.right.y,
            s * self.right.z,
            self.offset[0],
            -s * self.up.x,
            -s * self.up.y,
            -s * self.up.z,
            self.offset[1],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_axes_are_right_handed_orthonormal_frames() {
        for v in View::ALL {
            let (r, u, t) = v.axes();
            assert!((r.norm() - 1.0).abs() < 1e-15 && (u.norm() - 1.0).abs() < 1e-15);
            assert!(r.dot(&u).abs() < 1e-15 && r.dot(&t).abs() < 1e-15);
            // right × up = towards the viewer.
            assert!((r.cross(&u) - t).norm() < 1e-15, "{v:?}");
        }
    }

    #[test]
    fn fit_puts_the_extremes_on_the_box() {
        let pts = [Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.5)];
        let p = Projection::fit(View::Front, &pts, 10.0, 20.0, 200.0, 100.0);
        assert!((p.scale - 100.0).abs() < 1e-12);
        assert_eq!(p.px(&pts[0]), [10.0, 20.0 + 50.0 + 25.0]);
        assert_eq!(p.px(&pts[1]), [210.0, 20.0 + 25.0]);
        assert!(View::parse("perspective").is_err());
    }
}
