//! The display list every picture is drawn into, and its SVG writer. The PNG renderer
//! ([`super::raster`]) paints the same list, so both formats show the same picture.
//!
//! Coordinates are pixels, x to the right and y down, origin at the top left. Elements that
//! stand for something (a frame origin, the TCP, a plotted series) carry an `id` or a `class`
//! in the SVG, so a test or a user can find them.

use super::font::FONT_FAMILY;
use std::fmt::Write;

/// A point in pixels.
pub type P2 = [f64; 2];

/// An RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    pub const BLACK: Color = Color(0, 0, 0);
    pub const WHITE: Color = Color(255, 255, 255);

    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }

    /// The colour with every channel scaled by `k` (clamped to 0..255): shading keeps the hue.
    pub fn scaled(self, k: f64) -> Color {
        let f = |c: u8| (c as f64 * k).round().clamp(0.0, 255.0) as u8;
        Color(f(self.0), f(self.1), f(self.2))
    }
}

/// How an element is stroked and filled.
#[derive(Debug, Clone, PartialEq)]
pub struct Style {
    pub stroke: Option<Color>,
    pub width: f64,
    pub fill: Option<Color>,
    /// Opacity of the fill (0..1).
    pub fill_opacity: f64,
    /// Opacity of the stroke (0..1).
    pub stroke_opacity: f64,
    /// Dash pattern (px): on, off, ...
    pub dash: Option<Vec<f64>>,
}

impl Style {
    /// A stroke of `width` px.
    pub fn stroke(color: Color, width: f64) -> Style {
        Style {
            stroke: Some(color),
            width,
            fill: None,
            fill_opacity: 1.0,
            stroke_opacity: 1.0,
            dash: None,
        }
    }

    /// A fill without a stroke.
    pub fn fill(color: Color) -> Style {
        Style {
            stroke: None,
            width: 0.0,
            fill: Some(color),
            fill_opacity: 1.0,
            stroke_opacity: 1.0,
            dash: None,
        }
    }

    /// A fill with an outline.
    pub fn filled(fill: Color, stroke: Color, width: f64) -> Style {
        Style {
            stroke: Some(stroke),
            width,
            ..Style::fill(fill)
        }
    }

    pub fn dashed(mut self, pattern: &[f64]) -> Style {
        self.dash = Some(pattern.to_vec());
        self
    }

    pub fn fill_opacity(mut self, a: f64) -> Style {
        self.fill_opacity = a;
        self
    }

    pub fn stroke_opacity(mut self, a: f64) -> Style {
        self.stroke_opacity = a;
        self
    }
}

/// Horizontal alignment of a text at its anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

/// What an element draws.
#[derive(Debug, Clone, PartialEq)]
pub enum Prim {
    Line {
        a: P2,
        b: P2,
    },
    Polyline {
        points: Vec<P2>,
    },
    Polygon {
        points: Vec<P2>,
    },
    Circle {
        center: P2,
        radius: f64,
    },
    Rect {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
    },
    /// One line of text; `at` is the anchor on the baseline; `rotate` in degrees
    /// (clockwise, about `at`).
    Text {
        at: P2,
        text: String,
        size: f64,
        anchor: Anchor,
        color: Color,
        rotate: f64,
    },
}

/// One element of the display list.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    pub prim: Prim,
    pub style: Style,
    pub id: Option<String>,
    pub class: Option<String>,
    /// `data-*` attributes (name without the prefix, value).
    pub data: Vec<(String, String)>,
}

impl Item {
    /// Sets the SVG `id`.
    pub fn id(&mut self, id: impl Into<String>) -> &mut Item {
        self.id = Some(id.into());
        self
    }

    /// Sets the SVG `class`.
    pub fn class(&mut self, class: impl Into<String>) -> &mut Item {
        self.class = Some(class.into());
        self
    }

    /// Adds a `data-NAME` attribute.
    pub fn data(&mut self, name: &str, value: impl ToString) -> &mut Item {
        self.data.push((name.to_string(), value.to_string()));
        self
    }

    /// Turns a text by `degrees` about its anchor point (negative: counter-clockwise, as SVG's
    /// `rotate` with y down); other elements are left as they are.
    pub fn rotated(&mut self, degrees: f64) -> &mut Item {
        if let Prim::Text { rotate, .. } = &mut self.prim {
            *rotate = degrees;
        }
        self
    }
}

/// A picture: its size in pixels, a white background and the elements in paint order.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pub items: Vec<Item>,
    /// Extra attributes on the root `<svg>` element (`data-*`), e.g. the projection used.
    pub attributes: Vec<(String, String)>,
}

impl Canvas {
    pub fn new(width: u32, height: u32) -> Canvas {
        Canvas {
            width,
            height,
            items: Vec::new(),
            attributes: Vec::new(),
        }
    }

    /// Appends an element; returns it for adding an id or class.
    pub fn push(&mut self, prim: Prim, style: Style) -> &mut Item {
        self.items.push(Item {
            prim,
            style,
            id: None,
            class: None,
            data: Vec::new(),
        });
        let n = self.items.len();
        &mut self.items[n - 1]
    }

    pub fn line(&mut self, a: P2, b: P2, style: Style) -> &mut Item {
        self.push(Prim::Line { a, b }, style)
    }

    pub fn polyline(&mut self, points: Vec<P2>, style: Style) -> &mut Item {
        self.push(Prim::Polyline { points }, style)
    }

    pub fn polygon(&mut self, points: Vec<P2>, style: Style) -> &mut Item {
        self.push(Prim::Polygon { points }, style)
    }

    pub fn circle(&mut self, center: P2, radius: f64, style: Style) -> &mut Item {
        self.push(Prim::Circle { center, radius }, style)
    }

    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, style: Style) -> &mut Item {
        self.push(Prim::Rect { x, y, w, h }, style)
    }

    /// A line of text in `color`.
    /// The titles of a plot area's axes (`left`, `top`, `width`, `height` in pixels): the
    /// horizontal one 36 px below the area, the vertical one turned, `gap` px left of it.
    #[allow(clippy::too_many_arguments)]
    pub fn axis_titles(
        &mut self,
        left: f64,
        top: f64,
        width: f64,
        height: f64,
        gap: f64,
        horizontal: &str,
        vertical: &str,
        color: Color,
    ) {
        self.text(
            [left + width / 2.0, top + height + 36.0],
            horizontal,
            11.0,
            Anchor::Middle,
            color,
        );
        self.text(
            [left - gap, top + height / 2.0],
            vertical,
            11.0,
            Anchor::Middle,
            color,
        )
        .rotated(-90.0);
    }

    pub fn text(
        &mut self,
        at: P2,
        text: impl Into<String>,
        size: f64,
        anchor: Anchor,
        color: Color,
    ) -> &mut Item {
        self.push(
            Prim::Text {
                at,
                text: text.into(),
                size,
                anchor,
                color,
                rotate: 0.0,
            },
            Style::fill(color),
        )
    }

    /// An arrow from `a` to `b` with a filled head of `head` px.
    pub fn arrow(&mut self, a: P2, b: P2, color: Color, width: f64, head: f64) -> &mut Item {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len > 1e-9 {
            let (ux, uy) = (dx / len, dy / len);
            let h = head.min(len * 0.6);
            let base = [b[0] - ux * h, b[1] - uy * h];
            self.line(a, base, Style::stroke(color, width));
            let w = h * 0.45;
            self.polygon(
                vec![
                    b,
                    [base[0] - uy * w, base[1] + ux * w],
                    [base[0] + uy * w, base[1] - ux * w],
                ],
                Style::fill(color),
            )
        } else {
            self.line(a, b, Style::stroke(color, width))
        }
    }

    /// The picture as an SVG document.
    pub fn to_svg(&self) -> String {
        let mut s = String::with_capacity(256 + 96 * self.items.len());
        let _ = write!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="{FONT_FAMILY}""#,
            w = self.width,
            h = self.height
        );
        for (k, v) in &self.attributes {
            let _ = write!(s, r#" {k}="{}""#, escape(v));
        }
        s.push_str(">\n");
        let _ = writeln!(
            s,
            r#"<rect width="{}" height="{}" fill="white"/>"#,
            self.width, self.height
        );
        for item in &self.items {
            write_item(&mut s, item);
        }
        s.push_str("</svg>\n");
        s
    }
}

/// A number for SVG: at most 3 decimals, no trailing zeros.
pub fn num(v: f64) -> String {
    let mut t = format!("{:.3}", v);
    if t.contains('.') {
        while t.ends_with('0') {
            t.pop();
        }
        if t.ends_with('.') {
            t.pop();
        }
    }
    if t == "-0" {
        t = "0".into();
    }
    t
}

fn push_num(s: &mut String, v: f64) {
    s.push_str(&num(v));
}

fn points_attr(s: &mut String, pts: &[P2]) {
    s.push_str(r#" points=""#);
    for (i, p) in pts.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        push_num(s, p[0]);
        s.push(',');
        push_num(s, p[1]);
    }
    s.push('"');
}

/// XML-escapes text and attribute values.
pub fn escape(t: &str) -> String {
    let mut o = String::with_capacity(t.len());
    for c in t.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => o.push(c),
        }
    }
    o
}

fn style_attrs(s: &mut String, st: &Style, is_text: bool) {
    if is_text {
        return;
    }
    match st.fill {
        Some(c) => {
            let _ = write!(s, r#" fill="{}""#, c.hex());
            if st.fill_opacity < 1.0 {
                let _ = write!(s, r#" fill-opacity="{}""#, num(st.fill_opacity));
            }
        }
        None => s.push_str(r#" fill="none""#),
    }
    if let Some(c) = st.stroke {
        let _ = write!(
            s,
            r#" stroke="{}" stroke-width="{}" stroke-linejoin="round" stroke-linecap="round""#,
            c.hex(),
            num(st.width)
        );
        if st.stroke_opacity < 1.0 {
            let _ = write!(s, r#" stroke-opacity="{}""#, num(st.stroke_opacity));
        }
        if let Some(d) = &st.dash {
            let v: Vec<String> = d.iter().map(|x| num(*x)).collect();
            let _ = write!(s, r#" stroke-dasharray="{}""#, v.join(" "));
        }
    }
}

fn write_item(s: &mut String, item: &Item) {
    let mut head = String::new();
    if let Some(id) = &item.id {
        let _ = write!(head, r#" id="{}""#, escape(id));
    }
    if let Some(c) = &item.class {
        let _ = write!(head, r#" class="{}""#, escape(c));
    }
    for (k, v) in &item.data {
        let _ = write!(head, r#" data-{k}="{}""#, escape(v));
    }
    match &item.prim {
        Prim::Line { a, b } => {
            let _ = write!(
                s,
                r#"<line{head} x1="{}" y1="{}" x2="{}" y2="{}""#,
                num(a[0]),
                num(a[1]),
                num(b[0]),
                num(b[1])
            );
            style_attrs(s, &item.style, false);
            s.push_str("/>\n");
        }
        Prim::Polyline { points } => {
            let _ = write!(s, "<polyline{head}");
            points_attr(s, points);
            style_attrs(s, &item.style, false);
            s.push_str("/>\n");
        }
        Prim::Polygon { points } => {
            let _ = write!(s, "<polygon{head}");
            points_attr(s, points);
            style_attrs(s, &item.style, false);
            s.push_str("/>\n");
        }
        Prim::Circle { center, radius } => {
            let _ = write!(
                s,
                r#"<circle{head} cx="{}" cy="{}" r="{}""#,
                num(center[0]),
                num(center[1]),
                num(*radius)
            );
            style_attrs(s, &item.style, false);
            s.push_str("/>\n");
        }
        Prim::Rect { x, y, w, h } => {
            let _ = write!(
                s,
                r#"<rect{head} x="{}" y="{}" width="{}" height="{}""#,
                num(*x),
                num(*y),
                num(*w),
                num(*h)
            );
            style_attrs(s, &item.style, false);
            s.push_str("/>\n");
        }
        Prim::Text {
            at,
            text,
            size,
            anchor,
            color,
            rotate,
        } => {
            let anchor = match anchor {
                Anchor::Start => "start",
                Anchor::Middle => "middle",
                Anchor::End => "end",
            };
            let _ = write!(
                s,
                r#"<text{head} x="{}" y="{}" font-size="{}" text-anchor="{anchor}" fill="{}""#,
                num(at[0]),
                num(at[1]),
                num(*size),
                color.hex()
            );
            if *rotate != 0.0 {
                let _ = write!(
                    s,
                    r#" transform="rotate({} {} {})""#,
                    num(*rotate),
                    num(at[0]),
                    num(at[1])
                );
            }
            style_attrs(s, &item.style, true);
            let _ = writeln!(s, ">{}</text>", escape(text));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_never_negative_zero() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(1.25), "1.25");
        assert_eq!(num(-0.0001), "0");
        assert_eq!(num(123.4567), "123.457");
    }

    #[test]
    fn svg_carries_ids_classes_and_escaped_text() {
        let mut c = Canvas::new(10, 20);
        c.circle([1.0, 2.0], 3.0, Style::fill(Color::BLACK))
            .id("tcp");
        c.text([0.0, 5.0], "a<b & \"c\"", 12.0, Anchor::Start, Color::BLACK)
            .class("title")
            .data("x", 1);
        let s = c.to_svg();
        assert!(
            s.contains(r##"<circle id="tcp" cx="1" cy="2" r="3" fill="#000000"/>"##),
            "{s}"
        );
        assert!(
            s.contains(r#"class="title" data-x="1""#) && s.contains("a&lt;b &amp; &quot;c&quot;")
        );
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
    }
}
