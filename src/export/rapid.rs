//! ABB RAPID: not implemented yet. [`write`] and [`read`] say so (the command line refuses
//! `--to rapid` and `.mod` files before they are reached).

use super::program::{ParseError, Program};
use super::{Context, ExportError, File, Warning};

/// Not implemented: an error naming the language.
pub fn write(_ctx: &Context) -> Result<(Vec<File>, Vec<Warning>), ExportError> {
    Err(ExportError::NotImplemented { language: "RAPID" })
}

/// Not implemented: an error at the file's first line.
pub fn read(_src: &str, origin: &str) -> Result<Program, ParseError> {
    Err(ParseError {
        origin: origin.into(),
        line: 1,
        column: 1,
        message: "reading RAPID is not implemented yet".into(),
    })
}
