//! Headless pictures: robot drawings, trajectory plots and workspace maps, as SVG or PNG,
//! with no GUI and no system fonts. The only module that names the drawing crates.
//!
//! This layer reads plain data only: poses and shapes in metres ([`crate::math`],
//! [`crate::geometry`]), sampled time series and grids. It knows nothing of robot models,
//! controllers, scripts or recordings; the adapters that turn those into its input live above
//! it (`robosim draw`, `plot`, `workspace` in the command line; `draw()` and
//! `plot_trajectory()` in the script bindings).
//!
//! | file           | what it holds                                                      |
//! |----------------|--------------------------------------------------------------------|
//! | `canvas.rs`    | the display list (lines, polygons, circles, text) and its SVG writer |
//! | `raster.rs`    | PNG: the same display list painted with tiny-skia                  |
//! | `font.rs`      | the embedded font (DejaVu Sans subset): widths and glyph outlines  |
//! | `view.rs`      | the four views and the orthographic world → pixel projection       |
//! | `solid.rs`     | shapes as shaded, depth-sorted silhouettes                          |
//! | `robot.rs`     | [`RobotScene`] → a drawing of the robot and its cell               |
//! | `plot.rs`      | axes, ticks, min/max decimation; joint, TCP-speed and path plots   |
//! | `workspace.rs` | [`WorkspaceMap`] → a map of the reachable and dexterous regions    |
//!
//! **Why SVG by hand and tiny-skia for PNG.** An SVG is text: writing it directly gives every
//! element an `id`/`class` (tests find the TCP marker and each plotted sample by them) and
//! costs no crate. `plotters` would add 4 crates for SVG, but knows no 3D projection of
//! shapes, and its bitmap backend with fonts about 60; `resvg` (SVG → PNG with text) builds
//! 76 crates and took ≈ 470 s cold in release on the 2-core machine (while others built),
//! against ≈ 40 s for tiny-skia + ttf-parser (20 crates, 6 of them already in the tree).
//! So the PNG renderer paints the same display list with tiny-skia and fills glyph outlines
//! of the embedded font read by ttf-parser: the PNG shows what the SVG shows, and text
//! renders on a machine without fonts.
//!
//! **Files** are written whole or not at all: the picture is encoded in memory, written to a
//! temporary file beside the target and renamed over it ([`save`]).

mod canvas;
mod font;
mod plot;
mod raster;
mod robot;
mod solid;
mod view;
mod workspace;

pub use canvas::{Anchor, Canvas, Color, Item, Prim, Style, P2};
pub use font::text_width;
pub use plot::{
    decimate_min_max, nice_ticks, plot_joints, plot_path, plot_tcp_speed, JointSeries, MoveMark,
    PlotKind, Trajectory, Zone,
};
pub use robot::{
    draw_robot, BodyKind, DrawOptions, JointValue, LinkFrame, RobotScene, SceneBody, AXIS_COLORS,
    BASE_COLOR, FRAME_COLOR, TCP_COLOR,
};
pub use view::{Projection, View};
pub use workspace::{draw_workspace, Plane, WorkspaceMap, DEXTEROUS, OUTSIDE, REACHABLE};

use std::path::{Path, PathBuf};

/// Errors of the picture layer.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    #[error("unknown view {0:?}: expected iso, front, side or top")]
    UnknownView(String),
    #[error("unknown plot {0:?}: expected joints, tcp or path")]
    UnknownPlot(String),
    #[error("unknown plane {0:?}: expected xz or xy")]
    UnknownPlane(String),
    #[error("{}: unknown picture format: give a file name ending in .svg or .png", .0.display())]
    UnknownFormat(PathBuf),
    #[error("{}: cannot write picture: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot render picture: {0}")]
    Render(String),
    #[error("nothing to plot: {0}")]
    NoData(String),
}

/// The file formats pictures are written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Svg,
    Png,
}

impl Format {
    /// The format named by a file's extension (`.svg`, `.png`, any case).
    pub fn of_path(path: &Path) -> Result<Format, PictureError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("svg") => Ok(Format::Svg),
            Some("png") => Ok(Format::Png),
            _ => Err(PictureError::UnknownFormat(path.to_path_buf())),
        }
    }
}

/// The canvas encoded in `format`.
pub fn encode(canvas: &Canvas, format: Format) -> Result<Vec<u8>, PictureError> {
    match format {
        Format::Svg => Ok(canvas.to_svg().into_bytes()),
        Format::Png => raster::to_png(canvas),
    }
}

/// Writes the canvas to `path` as SVG or PNG (by its extension). The bytes go to a temporary
/// file in the same directory, which is then renamed over `path`: a reader never sees a
/// half-written picture, and a failure leaves no file behind (an existing one unchanged).
pub fn save(canvas: &Canvas, path: &Path) -> Result<(), PictureError> {
    let format = Format::of_path(path)?;
    let bytes = encode(canvas, format)?;
    write_atomically(path, &bytes)
}

/// Writes `bytes` to a temporary file beside `path` and renames it to `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), PictureError> {
    let werr = |source| PictureError::Write {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .ok_or_else(|| werr(std::io::Error::other("not a file name")))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if path.is_dir() {
        return Err(werr(std::io::Error::other("is a directory")));
    }
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(werr(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_follows_the_extension() {
        assert_eq!(Format::of_path(Path::new("a/b.SVG")).unwrap(), Format::Svg);
        assert_eq!(Format::of_path(Path::new("b.png")).unwrap(), Format::Png);
        let e = Format::of_path(Path::new("b.jpg")).unwrap_err().to_string();
        assert!(e.contains("b.jpg") && e.contains(".svg or .png"), "{e}");
    }

    #[test]
    fn a_failed_write_leaves_nothing_behind() {
        let dir = std::env::temp_dir().join(format!("robosim-pic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("sub-missing").join("x.svg");
        let e = save(&Canvas::new(4, 4), &target).unwrap_err().to_string();
        assert!(e.contains("cannot write picture"), "{e}");
        assert!(!target.exists());
        let ok = dir.join("y.svg");
        save(&Canvas::new(4, 4), &ok).unwrap();
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "only the picture, no temporary file");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
