//! PNG output: paints a [`Canvas`] with tiny-skia (anti-aliased, the same display list the
//! SVG is written from) and fills text from the embedded font's glyph outlines, so a PNG has
//! its labels on a machine without fonts. This file and [`super::font`] are the only places
//! that name tiny-skia and ttf-parser.

use super::canvas::{Anchor, Canvas, Color, Prim, Style, P2};
use super::font::{outline_text, text_width, PathSink};
use super::PictureError;
use tiny_skia::{
    FillRule, LineCap, LineJoin, Paint, Path, PathBuilder, Pixmap, Rect, Stroke, StrokeDash,
    Transform,
};

/// The canvas as PNG bytes (8-bit RGBA).
pub fn to_png(canvas: &Canvas) -> Result<Vec<u8>, PictureError> {
    let mut pm = Pixmap::new(canvas.width.max(1), canvas.height.max(1)).ok_or_else(|| {
        PictureError::Render(format!(
            "cannot make a {}×{} px image",
            canvas.width, canvas.height
        ))
    })?;
    pm.fill(tiny_skia::Color::WHITE);
    for item in &canvas.items {
        paint_item(&mut pm, &item.prim, &item.style);
    }
    pm.encode_png()
        .map_err(|e| PictureError::Render(format!("cannot encode PNG: {e}")))
}

fn paint(color: Color, opacity: f64) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(
        color.0,
        color.1,
        color.2,
        (opacity.clamp(0.0, 1.0) * 255.0).round() as u8,
    );
    p.anti_alias = true;
    p
}

fn poly_path(points: &[P2], close: bool) -> Option<Path> {
    let mut pb = PathBuilder::new();
    let (first, rest) = points.split_first()?;
    pb.move_to(first[0] as f32, first[1] as f32);
    for p in rest {
        pb.line_to(p[0] as f32, p[1] as f32);
    }
    if close {
        pb.close();
    }
    pb.finish()
}

fn fill_and_stroke(pm: &mut Pixmap, path: &Path, st: &Style) {
    fill_and_stroke_aa(pm, path, st, true);
}

/// `aa_fill: false` fills without anti-aliasing: abutting rectangles (workspace cells) then
/// leave no light seams between them.
fn fill_and_stroke_aa(pm: &mut Pixmap, path: &Path, st: &Style, aa_fill: bool) {
    if let Some(c) = st.fill {
        let mut p = paint(c, st.fill_opacity);
        p.anti_alias = aa_fill;
        pm.fill_path(path, &p, FillRule::Winding, Transform::identity(), None);
    }
    if let Some(c) = st.stroke {
        let stroke = Stroke {
            width: st.width as f32,
            line_cap: LineCap::Round,
            line_join: LineJoin::Round,
            dash: st
                .dash
                .as_ref()
                .and_then(|d| StrokeDash::new(d.iter().map(|x| *x as f32).collect(), 0.0)),
            ..Stroke::default()
        };
        pm.stroke_path(
            path,
            &paint(c, st.stroke_opacity),
            &stroke,
            Transform::identity(),
            None,
        );
    }
}

struct Builder(PathBuilder);

impl PathSink for Builder {
    fn move_to(&mut self, x: f64, y: f64) {
        self.0.move_to(x as f32, y as f32);
    }
    fn line_to(&mut self, x: f64, y: f64) {
        self.0.line_to(x as f32, y as f32);
    }
    fn quad_to(&mut self, x1: f64, y1: f64, x: f64, y: f64) {
        self.0.quad_to(x1 as f32, y1 as f32, x as f32, y as f32);
    }
    fn cubic_to(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, x: f64, y: f64) {
        self.0.cubic_to(
            x1 as f32, y1 as f32, x2 as f32, y2 as f32, x as f32, y as f32,
        );
    }
    fn close(&mut self) {
        self.0.close();
    }
}

fn paint_item(pm: &mut Pixmap, prim: &Prim, st: &Style) {
    match prim {
        Prim::Line { a, b } => {
            if let Some(p) = poly_path(&[*a, *b], false) {
                fill_and_stroke(
                    pm,
                    &p,
                    &Style {
                        fill: None,
                        ..st.clone()
                    },
                );
            }
        }
        Prim::Polyline { points } => {
            if let Some(p) = poly_path(points, false) {
                fill_and_stroke(pm, &p, st);
            }
        }
        Prim::Polygon { points } => {
            if let Some(p) = poly_path(points, true) {
                fill_and_stroke(pm, &p, st);
            }
        }
        Prim::Circle { center, radius } => {
            if let Some(p) =
                PathBuilder::from_circle(center[0] as f32, center[1] as f32, *radius as f32)
            {
                fill_and_stroke(pm, &p, st);
            }
        }
        Prim::Rect { x, y, w, h } => {
            if let Some(r) = Rect::from_xywh(*x as f32, *y as f32, *w as f32, *h as f32) {
                fill_and_stroke_aa(pm, &PathBuilder::from_rect(r), st, false);
            }
        }
        Prim::Text {
            at,
            text,
            size,
            anchor,
            color,
            rotate,
        } => {
            let w = text_width(text, *size);
            let x0 = match anchor {
                Anchor::Start => 0.0,
                Anchor::Middle => -w / 2.0,
                Anchor::End => -w,
            };
            let mut b = Builder(PathBuilder::new());
            outline_text(text, *size, x0, 0.0, &mut b);
            if let Some(path) = b.0.finish() {
                let t = Transform::from_translate(at[0] as f32, at[1] as f32)
                    .pre_rotate(*rotate as f32);
                pm.fill_path(&path, &paint(*color, 1.0), FillRule::Winding, t, None);
            }
        }
    }
}
