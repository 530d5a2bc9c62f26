//! The embedded font: DejaVu Sans, cut down to Latin, Greek and the symbols pictures use
//! (`assets/fonts/DejaVuSans-robosim.ttf`, 33 kB, licence beside it). The SVG names the same
//! family, so a viewer with DejaVu installed shows the same widths; the PNG renderer fills
//! the glyph outlines itself, so PNG text needs no system font.
//!
//! Layout is one line, left to right, by advance widths (no kerning, no shaping): enough for
//! labels, numbers and titles.

use std::sync::OnceLock;
use ttf_parser::{Face, GlyphId, OutlineBuilder};

static FONT_DATA: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-robosim.ttf");

/// The SVG `font-family` matching the embedded font.
pub const FONT_FAMILY: &str = "DejaVu Sans, Verdana, sans-serif";

fn face() -> Option<&'static Face<'static>> {
    static FACE: OnceLock<Option<Face<'static>>> = OnceLock::new();
    FACE.get_or_init(|| Face::parse(FONT_DATA, 0).ok()).as_ref()
}

fn glyph(face: &Face<'_>, c: char) -> GlyphId {
    face.glyph_index(c)
        .or_else(|| face.glyph_index('?'))
        .unwrap_or(GlyphId(0))
}

/// Width of `text` set at `size` px (the sum of the glyphs' advances).
pub fn text_width(text: &str, size: f64) -> f64 {
    let Some(face) = face() else {
        // Cannot happen with the embedded file; an estimate keeps layout going.
        return 0.6 * size * text.chars().count() as f64;
    };
    let scale = size / face.units_per_em() as f64;
    text.chars()
        .map(|c| face.glyph_hor_advance(glyph(face, c)).unwrap_or(0) as f64 * scale)
        .sum()
}

/// Receives glyph outlines in pixel coordinates (y down).
pub trait PathSink {
    fn move_to(&mut self, x: f64, y: f64);
    fn line_to(&mut self, x: f64, y: f64);
    fn quad_to(&mut self, x1: f64, y1: f64, x: f64, y: f64);
    fn cubic_to(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, x: f64, y: f64);
    fn close(&mut self);
}

struct Scaled<'a, S: PathSink> {
    sink: &'a mut S,
    x0: f64,
    y0: f64,
    scale: f64,
}

impl<S: PathSink> Scaled<'_, S> {
    fn p(&self, x: f32, y: f32) -> (f64, f64) {
        (
            self.x0 + x as f64 * self.scale,
            self.y0 - y as f64 * self.scale,
        )
    }
}

impl<S: PathSink> OutlineBuilder for Scaled<'_, S> {
    fn move_to(&mut self, x: f32, y: f32) {
        let (x, y) = self.p(x, y);
        self.sink.move_to(x, y);
    }
    fn line_to(&mut self, x: f32, y: f32) {
        let (x, y) = self.p(x, y);
        self.sink.line_to(x, y);
    }
    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        let (a, b) = self.p(x1, y1);
        let (x, y) = self.p(x, y);
        self.sink.quad_to(a, b, x, y);
    }
    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        let (a, b) = self.p(x1, y1);
        let (c, d) = self.p(x2, y2);
        let (x, y) = self.p(x, y);
        self.sink.cubic_to(a, b, c, d, x, y);
    }
    fn close(&mut self) {
        self.sink.close();
    }
}

/// Writes the outlines of `text` set at `size` px with its baseline starting at `(x, y)`.
pub fn outline_text(text: &str, size: f64, x: f64, y: f64, sink: &mut impl PathSink) {
    let Some(face) = face() else {
        return;
    };
    let scale = size / face.units_per_em() as f64;
    let mut pen = x;
    for c in text.chars() {
        let g = glyph(face, c);
        let mut s = Scaled {
            sink: &mut *sink,
            x0: pen,
            y0: y,
            scale,
        };
        face.outline_glyph(g, &mut s);
        pen += face.glyph_hor_advance(g).unwrap_or(0) as f64 * scale;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_parses_and_has_the_symbols_pictures_use() {
        let face = face().expect("embedded font parses");
        for c in "09azAZ°²³−·×θφαΔ≤≥→".chars() {
            assert!(face.glyph_index(c).is_some(), "{c:?} missing");
        }
        // DejaVu Sans digits are all 1303/2048 em wide (tabular figures).
        let w = text_width("0123456789", 20.48);
        assert!((w - 10.0 * 13.03).abs() < 1e-9, "{w}");
    }
}
