//! `dimdem.Scene`: a checked scene (the host's [`Scene`]), loaded from a file or TOML text,
//! or built from a dict (written as TOML and read back, so it is checked as a file is; its
//! messages then name the key and stage but no line, since the user wrote no text). A scene is
//! immutable: [`PyScene::replace`] returns a new one. It pickles as its text, so it can be
//! shipped to another process.

use std::path::PathBuf;

use dimdem::error::InputError;
use dimdem::scene::Scene;
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};

use crate::errors;

/// A scene as `dimdem run` reads it: material, particles, numerics, output and stages, in
/// the file's units (SI with `units = "si"`, else the paper's dimensionless units).
#[pyclass(module = "dimdem", name = "Scene", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct PyScene {
    pub inner: Scene,
}

/// `text` read as a scene named `name` (the file of its messages), its packings found under
/// `dir`.
fn parse(py: Python<'_>, text: &str, name: &str, dir: PathBuf, derived: bool) -> PyResult<PyScene> {
    Scene::parse_text(text, name, dir, derived).map(|inner| PyScene { inner }).map_err(|e| errors::input(py, &e))
}

/// The TOML text of the JSON object `json` (a scene's keys as a dict), as `name`.
fn toml_of_json(py: Python<'_>, json: &str, name: &str) -> PyResult<String> {
    let bad = |e: &dyn std::fmt::Display| errors::input(py, &InputError::at(name, None, None, e));
    let value: toml::Value = serde_json::from_str(json).map_err(|e| bad(&e))?;
    if !value.is_table() {
        return Err(bad(&"a scene is a dict of tables ({\"material\": {...}, \"stage\": [...], ...})"));
    }
    toml::to_string(&value).map_err(|e| bad(&e))
}

/// `json.dumps(obj)`: a dict's keys and values as JSON (None, which TOML cannot hold, stays
/// `null` and is refused by [`toml_of_json`]).
fn dumps(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<String> {
    py.import("json")?.call_method1("dumps", (obj,))?.extract()
}

/// `base` with `changes` merged in: objects key by key, anything else replaced.
fn merge(base: &mut serde_json::Value, changes: serde_json::Value) {
    match (base, changes) {
        (serde_json::Value::Object(b), serde_json::Value::Object(c)) => {
            for (k, v) in c {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

#[pymethods]
impl PyScene {
    /// Reads and checks the scene file at `path` (TOML); relative packing paths are found
    /// beside it. Raises `dimdem.InputError` with the file, line and key at fault.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Scene::from_file(&path).map(|inner| Self { inner }).map_err(|e| errors::input(py, &e))
    }

    /// Reads and checks a scene from TOML `text`; `name` is the file its messages name,
    /// `dir` the directory relative packing paths are found in (default: the working one).
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>", dir = None))]
    fn from_toml(py: Python<'_>, text: &str, name: &str, dir: Option<PathBuf>) -> PyResult<Self> {
        parse(py, text, name, dir.unwrap_or_else(|| PathBuf::from(".")), false)
    }

    /// A scene from a dict of its tables, as `to_dict` returns them (`{"material": {...},
    /// "particles": {...}, "stage": [{...}, ...]}`); `dir` as for `from_toml`.
    #[staticmethod]
    #[pyo3(signature = (d, dir = None))]
    pub(crate) fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>, dir: Option<PathBuf>) -> PyResult<Self> {
        let text = toml_of_json(py, &dumps(py, d)?, "<dict>")?;
        parse(py, &text, "<dict>", dir.unwrap_or_else(|| PathBuf::from(".")), true)
    }

    /// The built-in default scene (`dimdem run` without a scene file).
    #[staticmethod]
    fn default() -> Self {
        Self { inner: Scene::default_scene() }
    }

    /// The scene's TOML text (as read, or as written from a dict).
    fn to_toml(&self) -> String {
        self.inner.text.clone()
    }

    /// The scene's keys as a dict of tables (what `from_dict` takes).
    pub(crate) fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (self.json(py)?,))
    }

    /// A new scene: this one's keys with `changes` merged in (dicts key by key, anything else,
    /// `stage` lists included, replaced), checked anew. E.g.
    /// `scene.replace({"numerics": {"damping_ratio": 0.05}})`.
    fn replace(&self, py: Python<'_>, changes: &Bound<'_, PyAny>) -> PyResult<Self> {
        let name = format!("{} (replaced)", self.inner.source);
        let bad = |e: serde_json::Error| errors::input(py, &InputError::at(&name, None, None, e));
        let mut base: serde_json::Value = serde_json::from_str(&self.json(py)?).map_err(bad)?;
        merge(&mut base, serde_json::from_str(&dumps(py, changes)?).map_err(bad)?);
        let text = toml_of_json(py, &base.to_string(), &name)?;
        parse(py, &text, &name, self.inner.dir.clone(), true)
    }

    /// The file (or description) the scene came from, as its messages name it.
    #[getter]
    fn source(&self) -> String {
        self.inner.source.clone()
    }

    /// The directory relative packing paths are found in.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.inner.dir.clone()
    }

    /// Pickles as (text, source, dir, derived): read back and checked in the other process.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let s = &self.inner;
        let args = (s.text.clone(), s.source.clone(), s.dir.clone(), s.derived);
        Ok((py.get_type::<Self>().getattr("_restore")?, args.into_pyobject(py)?))
    }

    #[classmethod]
    fn _restore(
        _cls: &Bound<'_, PyType>,
        py: Python<'_>,
        text: &str,
        source: &str,
        dir: PathBuf,
        derived: bool,
    ) -> PyResult<Self> {
        parse(py, text, source, dir, derived)
    }

    fn __repr__(&self) -> String {
        format!("dimdem.Scene({:?})", self.inner.source)
    }
}

impl PyScene {
    /// The scene's keys as JSON text (TOML has nothing JSON cannot hold but dates, which no
    /// scene key takes).
    fn json(&self, py: Python<'_>) -> PyResult<String> {
        let bad = |e: &dyn std::fmt::Display| errors::input(py, &InputError::at(&self.inner.source, None, None, e));
        let value: toml::Value = toml::from_str(&self.inner.text).map_err(|e| bad(&e))?;
        serde_json::to_string(&value).map_err(|e| bad(&e))
    }
}
