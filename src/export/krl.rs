//! KRL.
use super::program::{ParseError, Program};
use super::{Context, ExportError, File, Warning};
pub fn write(_ctx: &Context) -> Result<(Vec<File>, Vec<Warning>), ExportError> {
    todo!()
}
pub fn read(_src: &str, _dat: Option<&str>, origin: &str) -> Result<Program, ParseError> {
    Err(ParseError {
        origin: origin.into(),
        line: 1,
        column: 1,
        message: "todo".into(),
    })
}
