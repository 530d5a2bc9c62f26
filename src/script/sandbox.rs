//! What a script may read: modules next to the script being run, and robot files by bare
//! name from the robots directory (or the file given with `--robot`). Nothing else.
//!
//! Import paths follow the one rule of [`crate::files`] (relative, plain components,
//! canonicalised inside the script's directory, regular files only, size-capped), and the
//! module is read and compiled here rather than by Rhai's file resolver, so that
//!
//! * a module that imports itself, directly or through others, is an error naming the
//!   cycle (`import cycle: a.rhai → b.rhai → a.rhai`), not a stack overflow;
//! * imports nest at most [`MAX_IMPORT_DEPTH`] deep (each level is a fresh Rhai evaluation
//!   on the native stack);
//! * each module file is compiled and evaluated once per run (later imports share it).

use crate::files::{self, Access};
use rhai::{Engine, EvalAltResult, Module, ModuleResolver, Position, Scope, Shared};
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// How deeply imports may nest (a module importing a module importing …).
pub const MAX_IMPORT_DEPTH: usize = 16;

/// Resolves `import "name" as m;` to `<script dir>/name.rhai`, and refuses everything else.
pub struct ImportResolver {
    /// The script's directory, canonicalised; `None` when imports are not allowed.
    base: Option<PathBuf>,
    /// The files being imported right now, outermost first (the running script at the bottom).
    stack: RefCell<Vec<PathBuf>>,
    /// Modules already evaluated in this run, by canonical path.
    cache: RefCell<HashMap<PathBuf, Shared<Module>>>,
}

impl ImportResolver {
    /// A resolver for scripts in `dir`; `None` allows no imports at all. `script` is the
    /// running script's file, the bottom of the import chain (a module importing it is a
    /// cycle).
    pub fn new(dir: Option<PathBuf>, script: Option<&Path>) -> ImportResolver {
        let base = dir.and_then(|d| d.canonicalize().ok());
        let stack = script
            .and_then(|s| s.canonicalize().ok())
            .into_iter()
            .collect();
        ImportResolver {
            base,
            stack: RefCell::new(stack),
            cache: RefCell::new(HashMap::new()),
        }
    }
}

fn refuse(path: &str, why: &str, pos: Position) -> Box<EvalAltResult> {
    Box::new(EvalAltResult::ErrorRuntime(
        format!("import {path:?} refused: {why}").into(),
        pos,
    ))
}

/// Checks an import path: relative, only normal components, no `..`.
fn check_import_path(path: &str) -> Result<(), String> {
    files::check_name(path).map_err(|e| {
        if e.contains("absolute") {
            "absolute paths are not allowed; modules are looked up next to the script".into()
        } else if e.contains("..") {
            "`..` is not allowed; modules must lie in the script's directory".into()
        } else {
            e.replace("file names", "module names")
                .replace("the file name", "the module name")
        }
    })
}

/// A short name of a module file for messages (its file name).
fn short(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// Pops the import stack when a module's evaluation ends, however it ends.
struct Popped<'a>(&'a RefCell<Vec<PathBuf>>);

impl Drop for Popped<'_> {
    fn drop(&mut self) {
        self.0.borrow_mut().pop();
    }
}

impl ModuleResolver for ImportResolver {
    fn resolve(
        &self,
        engine: &Engine,
        _source: Option<&str>,
        path: &str,
        pos: Position,
    ) -> Result<Shared<Module>, Box<EvalAltResult>> {
        let Some(base) = &self.base else {
            return Err(refuse(
                path,
                "imports are only available when running a script file",
                pos,
            ));
        };
        check_import_path(path).map_err(|why| refuse(path, &why, pos))?;
        // Rhai's convention: the module's file is the name with the extension `.rhai`.
        let name = Path::new(path).with_extension("rhai");
        let real = match files::resolve(base, &name.to_string_lossy(), Access::Read) {
            Ok(real) => real,
            Err(why) if why.starts_with("no file") => {
                return Err(Box::new(EvalAltResult::ErrorModuleNotFound(
                    path.to_string(),
                    pos,
                )))
            }
            Err(why) if why.contains("outside") => {
                return Err(refuse(
                    path,
                    "the file lies outside the script's directory",
                    pos,
                ))
            }
            Err(why) => return Err(refuse(path, &why, pos)),
        };
        if let Some(m) = self.cache.borrow().get(&real) {
            return Ok(m.clone());
        }
        {
            let stack = self.stack.borrow();
            if let Some(i) = stack.iter().position(|p| *p == real) {
                let chain: Vec<String> = stack[i..]
                    .iter()
                    .chain(std::iter::once(&real))
                    .map(|p| short(p))
                    .collect();
                return Err(refuse(
                    path,
                    &format!("import cycle: {}", chain.join(" → ")),
                    pos,
                ));
            }
            if stack.len() > MAX_IMPORT_DEPTH {
                return Err(refuse(
                    path,
                    &format!("imports nest more than {MAX_IMPORT_DEPTH} levels deep"),
                    pos,
                ));
            }
        }
        let text = files::read_text(&real).map_err(|e| refuse(path, &e.to_string(), pos))?;
        let mut ast = engine.compile(&text).map_err(|e| {
            Box::new(EvalAltResult::ErrorInModule(
                path.to_string(),
                e.into(),
                pos,
            ))
        })?;
        ast.set_source(path);
        self.stack.borrow_mut().push(real.clone());
        let module = {
            let _pop = Popped(&self.stack);
            Module::eval_ast_as_new(Scope::new(), &ast, engine)
                .map_err(|e| Box::new(EvalAltResult::ErrorInModule(path.to_string(), e, pos)))?
        };
        let module: Shared<Module> = module.into();
        self.cache.borrow_mut().insert(real, module.clone());
        Ok(module)
    }
}

/// The robot files a script may load.
#[derive(Debug, Clone)]
pub struct RobotFiles {
    /// The file given with `--robot`.
    pub robot: Option<PathBuf>,
    /// Where `load_robot("name")` looks for `name.toml`.
    pub robots_dir: PathBuf,
    /// The scene given with `--scene`, loaded into every controller the program creates.
    pub scene: Option<PathBuf>,
}

impl RobotFiles {
    /// The path of robot `name` (a bare name such as `ur5`, optionally with `.toml`).
    pub fn by_name(&self, name: &str) -> Result<PathBuf, String> {
        let bare = name.strip_suffix(".toml").unwrap_or(name);
        let ok_char = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.';
        if bare.is_empty() || bare.starts_with('.') || !bare.chars().all(ok_char) {
            return Err(format!(
                "load_robot({name:?}): expected a bare robot name such as \"ur5\" (letters, digits, `_`, `-`; no paths), looked up as NAME.toml in {}",
                self.robots_dir.display()
            ));
        }
        let file = self.robots_dir.join(format!("{bare}.toml"));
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
                (p.extension()? == "toml").then(|| p.file_stem()?.to_str().map(str::to_string))?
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
        };
        for bad in ["../secret", "/etc/passwd", "a/b", ".hidden", "", "x\\y"] {
            let e = files.by_name(bad).unwrap_err();
            assert!(e.contains("bare robot name"), "{bad}: {e}");
        }
        assert!(files.given().unwrap_err().contains("--robot"));
    }
}
