//! What a script may read: modules next to the script being run, and robot files by bare
//! name from the robots directory (or the file given with `--robot`). Nothing else.
//!
//! Import paths are checked before any file is touched (no absolute paths, no `..`, no
//! backslashes or drive letters), and the file found is canonicalised and must still lie
//! inside the script's directory, so a symbolic link cannot lead out of it either.

use rhai::module_resolvers::FileModuleResolver;
use rhai::{Engine, EvalAltResult, Module, ModuleResolver, Position, Shared};
use std::path::{Component, Path, PathBuf};

/// Resolves `import "name" as m;` to `<script dir>/name.rhai`, and refuses everything else.
pub struct ImportResolver {
    /// The script's directory, canonicalised; `None` when imports are not allowed.
    base: Option<PathBuf>,
    inner: Option<FileModuleResolver>,
}

impl ImportResolver {
    /// A resolver for scripts in `dir`; `None` allows no imports at all.
    pub fn new(dir: Option<PathBuf>) -> ImportResolver {
        let base = dir.and_then(|d| d.canonicalize().ok());
        let inner = base.as_ref().map(FileModuleResolver::new_with_path);
        ImportResolver { base, inner }
    }
}

fn refuse(path: &str, why: &str, pos: Position) -> Box<EvalAltResult> {
    Box::new(EvalAltResult::ErrorRuntime(
        format!("import {path:?} refused: {why}").into(),
        pos,
    ))
}

/// Checks an import path: relative, only normal components, no `..`.
fn check_import_path(path: &str) -> Result<(), &'static str> {
    if path.is_empty() {
        return Err("the module name is empty");
    }
    if path.contains('\\') || path.contains(':') || path.contains('\0') {
        return Err("module names may not contain `\\`, `:` or NUL");
    }
    let p = Path::new(path);
    if p.is_absolute() || path.starts_with('/') {
        return Err("absolute paths are not allowed; modules are looked up next to the script");
    }
    for c in p.components() {
        match c {
            Component::Normal(_) => {}
            Component::CurDir => {}
            _ => return Err("`..` is not allowed; modules must lie in the script's directory"),
        }
    }
    Ok(())
}

impl ModuleResolver for ImportResolver {
    fn resolve(
        &self,
        engine: &Engine,
        source: Option<&str>,
        path: &str,
        pos: Position,
    ) -> Result<Shared<Module>, Box<EvalAltResult>> {
        let (Some(base), Some(inner)) = (&self.base, &self.inner) else {
            return Err(refuse(
                path,
                "imports are only available when running a script file",
                pos,
            ));
        };
        check_import_path(path).map_err(|why| refuse(path, why, pos))?;
        // The same file the inner resolver will read (it forces the `.rhai` extension).
        let mut file = base.join(path);
        file.set_extension("rhai");
        match file.canonicalize() {
            Ok(real) if real.starts_with(base) => {}
            Ok(_) => {
                return Err(refuse(
                    path,
                    "the file lies outside the script's directory",
                    pos,
                ))
            }
            Err(_) => {
                return Err(Box::new(EvalAltResult::ErrorModuleNotFound(
                    path.to_string(),
                    pos,
                )))
            }
        }
        inner.resolve(engine, source, path, pos)
    }
}

/// The robot files a script may load.
#[derive(Debug, Clone)]
pub struct RobotFiles {
    /// The file given with `--robot`.
    pub robot: Option<PathBuf>,
    /// Where `load_robot("name")` looks for `name.toml` (or `name.urdf`).
    pub robots_dir: PathBuf,
    /// The scene given with `--scene`, loaded into every controller the program creates.
    pub scene: Option<PathBuf>,
    /// How robot files are read (`--tip` applies to the `--robot` file only; package paths
    /// to every file).
    pub options: crate::model::LoadOptions,
}

impl RobotFiles {
    /// Loads a robot file found by [`RobotFiles::by_name`] or [`RobotFiles::given`].
    pub fn load(&self, path: &Path) -> Result<crate::model::RobotModel, crate::model::ModelError> {
        let given = self
            .robot
            .as_deref()
            .is_some_and(|g| g == path || g.canonicalize().ok() == path.canonicalize().ok());
        if given {
            crate::model::load_robot_file(path, &self.options)
        } else {
            let opts = crate::model::LoadOptions {
                tip: None,
                ..self.options.clone()
            };
            crate::model::load_robot_file(path, &opts)
        }
    }

    /// The path of robot `name` (a bare name such as `ur5`, optionally with `.toml`, or a
    /// URDF's name with `.urdf`; a bare name without a `NAME.toml` may be `NAME.urdf`).
    pub fn by_name(&self, name: &str) -> Result<PathBuf, String> {
        let (bare, ext) = match (name.strip_suffix(".toml"), name.strip_suffix(".urdf")) {
            (Some(b), _) => (b, "toml"),
            (_, Some(b)) => (b, "urdf"),
            _ => {
                let urdf_only = !self.robots_dir.join(format!("{name}.toml")).exists()
                    && self.robots_dir.join(format!("{name}.urdf")).exists();
                (name, if urdf_only { "urdf" } else { "toml" })
            }
        };
        let ok_char = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.';
        if bare.is_empty() || bare.starts_with('.') || !bare.chars().all(ok_char) {
            return Err(format!(
                "load_robot({name:?}): expected a bare robot name such as \"ur5\" (letters, digits, `_`, `-`; no paths), looked up as NAME.toml (or NAME.urdf) in {}",
                self.robots_dir.display()
            ));
        }
        let file = self.robots_dir.join(format!("{bare}.{ext}"));
        let dir = self.robots_dir.canonicalize().map_err(|e| {
            format!(
                "load_robot({name:?}): cannot open the robots directory {}: {e}",
                self.robots_dir.display()
            )
        })?;
        match file.canonicalize() {
            Ok(real) if real.starts_with(&dir) => Ok(real),
            Ok(_) => Err(format!(
                "load_robot({name:?}): {} lies outside the robots directory",
                file.display()
            )),
            Err(_) => Err(format!(
                "load_robot({name:?}): no robot file {} (available: {})",
                file.display(),
                self.available().join(", ")
            )),
        }
    }

    /// The `--robot` file.
    pub fn given(&self) -> Result<PathBuf, String> {
        self.robot.clone().ok_or_else(|| {
            "robot(): no robot file was given; run with --robot FILE, or use load_robot(\"name\")".to_string()
        })
    }

    /// Names of the robot files in the robots directory, sorted.
    pub fn available(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.robots_dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let p = e.path();
                match p.extension()?.to_str()? {
                    "toml" => p.file_stem()?.to_str().map(str::to_string),
                    "urdf" => p.file_name()?.to_str().map(str::to_string),
                    _ => None,
                }
            })
            .collect();
        names.sort();
        names
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn import_paths_must_stay_below_the_script() {
        assert!(check_import_path("lib").is_ok());
        assert!(check_import_path("sub/lib").is_ok());
        for bad in ["", "/etc/passwd", "../x", "a/../../x", "C:\\x", "a\\b"] {
            assert!(check_import_path(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn robot_names_are_bare() {
        let files = RobotFiles {
            robot: None,
            robots_dir: PathBuf::from("/nonexistent-robots"),
            scene: None,
            options: Default::default(),
        };
        for bad in ["../secret", "/etc/passwd", "a/b", ".hidden", "", "x\\y"] {
            let e = files.by_name(bad).unwrap_err();
            assert!(e.contains("bare robot name"), "{bad}: {e}");
        }
        assert!(files.given().unwrap_err().contains("--robot"));
    }
}
