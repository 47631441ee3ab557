//! The files `advise` writes: `advice.toml`, the user's scene with the advised numerics (its
//! comments kept, a comment on each changed line saying why; it runs as it is), and
//! `advice.json`.

use std::path::Path;

use serde_json::json;
use toml_edit::{ArrayOfTables, DocumentMut, Item, Table, Value};

use super::{to_json, Advice, Setting};
use crate::error::{Error, InputError};
use crate::scene::{Scene, Stability};
use crate::sweep::replicas::first_shear;
use crate::sweep::{scene_dt, Step};

/// The advised setting as JSON: the step, the kernel, the rates, the damping of the shear
/// (mass, local and the dashpots' restitution) and its ramp.
pub fn setting_json(s: &Setting) -> serde_json::Value {
    let step = match s.step {
        Step::Fixed(dt, pol) => json!({ "time_step": "fixed", "dt_over_dt_c": dt, "stability": stability_name(pol) }),
        Step::Adaptive(safety) => json!({ "time_step": "adaptive", "safety": safety }),
    };
    json!({
        "step": step,
        "precision": s.precision.name(),
        "math": s.math.name(),
        "strain_rate_factor": s.rates,
        "damping_ratio_shear": s.damping_ratio,
        "damp_rotations": s.damp_rotations,
        "local_damping_shear": s.local_damping,
        "ramp_strain": s.ramp_strain,
        "restitution": s.restitution,
    })
}

fn stability_name(s: Stability) -> &'static str {
    match s {
        Stability::Paper => "paper",
        Stability::Rigorous => "rigorous",
    }
}

/// Writes `advice.json`.
pub fn advice_json(path: &Path, a: &Advice) -> Result<(), crate::error::Error> {
    // (a JSON value always serialises)
    let text = serde_json::to_string_pretty(&to_json(a)).unwrap_or_default();
    std::fs::write(path, text + "\n").map_err(|e| crate::error::Error::io(path, e))
}

/// A TOML value of a scene key (floats, integers, booleans, strings, arrays of them).
fn edit_value(v: &toml::Value) -> Option<Value> {
    Some(match v {
        toml::Value::Float(x) => Value::from(*x),
        toml::Value::Integer(i) => Value::from(*i),
        toml::Value::Boolean(b) => Value::from(*b),
        toml::Value::String(s) => Value::from(s.as_str()),
        toml::Value::Array(a) => {
            let mut arr = toml_edit::Array::new();
            for x in a {
                arr.push(edit_value(x)?);
            }
            Value::Array(arr)
        }
        _ => return None,
    })
}

/// Sets `key` of `table` to `v` with the comment `why` (and the old value) after it, when it
/// differs from what is written; `None` removes the key.
fn set(table: &mut toml_edit::Table, key: &str, v: Option<Value>, why: &str) {
    let written = table.get(key).and_then(Item::as_value);
    // the value as written, and the comment after it (kept after the new one)
    let old = written.map(|x| {
        let mut bare = x.clone();
        bare.decor_mut().clear();
        bare.to_string().trim().to_string()
    });
    let note = written
        .and_then(|x| {
            x.decor().suffix().and_then(|r| r.as_str()).map(|c| c.trim().trim_start_matches('#').trim().to_string())
        })
        .filter(|c| !c.is_empty())
        .map_or(String::new(), |c| format!("; {c}"));
    match v {
        None => {
            table.remove(key);
        }
        Some(mut v) => {
            let new = v.to_string().trim().to_string();
            if old.as_deref() == Some(new.as_str()) {
                return;
            }
            let was = old.map_or("not set".to_string(), |o| format!("was {o}"));
            v.decor_mut().set_prefix(" ");
            v.decor_mut().set_suffix(format!("  # advised ({was}): {why}{note}"));
            table.insert(key, Item::Value(v));
        }
    }
}

/// The top-level table `name` of `doc`, made empty if the scene has none; `None` when the key
/// holds something else.
fn top_table<'d>(doc: &'d mut DocumentMut, name: &str) -> Option<&'d mut toml_edit::Table> {
    if !doc.contains_key(name) {
        doc.insert(name, Item::Table(toml_edit::Table::new()));
    }
    doc[name].as_table_mut()
}

/// Writes `advice.toml`: `base`'s text with the chosen setting of `a` (relative to `swept`, the
/// scene the sweep ran on), then checks that it reads back as a scene.
pub fn advice_toml(path: &Path, base: &Scene, swept: &Scene, a: &Advice) -> Result<(), Error> {
    let bad = |e: String| Error::io(path, std::io::Error::other(e));
    let mut doc: DocumentMut = base.text.parse().map_err(|e: toml_edit::TomlError| bad(e.to_string()))?;
    let s = &a.chosen.setting;
    let why = format!(
        "every error within {} of the quasi-static reference at 2 SE over {} replicas, {:.2}x the speed of the scene's settings",
        a.tolerance,
        a.replicas,
        a.scene.wall_s / a.chosen.wall_s
    );
    let why =
        if a.met { why } else { format!("the closest to tolerance {} the sweep found (it misses it)", a.tolerance) };
    let n = top_table(&mut doc, "numerics").ok_or_else(|| bad("[numerics] is not a table".into()))?;
    advised_numerics(n, s, &why);
    // the dashpots are the material's: the preparation runs with them too, as the header says
    if let Some(e) = s.restitution.filter(|&e| e != base.keys.material.restitution.unwrap_or(1.0)) {
        let m = top_table(&mut doc, "material").ok_or_else(|| bad("[material] is not a table".into()))?;
        set(m, "restitution", Some(Value::from(e)), &why);
    }
    let stages = doc["stage"].as_array_of_tables_mut().ok_or_else(|| bad("no [[stage]] tables".into()))?;
    advised_stages(stages, base, swept, s, &why);
    // a relative packing path is relative to the scene's directory, not to this file's
    if let Some(p) = base.keys.particles.packing.as_ref().filter(|p| Path::new(p).is_relative()) {
        if let Some(t) = doc.get_mut("particles").and_then(Item::as_table_mut) {
            let abs = base.dir.join(p).display().to_string();
            set(t, "packing", Some(Value::from(abs.as_str())), "the path from this file's directory");
        }
    }
    let head = format!(
        "# advice.toml, written by `dimdem advise --tolerance {}` from {}.\n# Advised: {}.\n# The errors were measured on the shear stages, from samples prepared as in that scene; the\n# preparation stages below run with these numerics too.\n",
        a.tolerance,
        base.source,
        s.describe()
    );
    let text = head + &doc.to_string();
    let dir = path.parent().unwrap_or(Path::new("."));
    Scene::parse(&text, &path.display().to_string(), dir.to_path_buf())
        .map_err(|e| InputError::new(format!("advice.toml does not read back as a scene (a bug): {e}")))?;
    std::fs::write(path, text).map_err(|e| Error::io(path, e))
}

/// `[numerics]` `n` of the advised setting `s`: its step (fixed, with its policy, or
/// adaptive), precision, math and spins' damping, each changed line commented with `why`.
fn advised_numerics(n: &mut Table, s: &Setting, why: &str) {
    match s.step {
        Step::Fixed(dt, pol) => {
            if n.contains_key("time_step") {
                set(n, "time_step", None, why);
                set(n, "safety", None, why);
            }
            set(n, "dt_over_dt_c", Some(Value::from(dt)), why);
            if pol == Stability::Rigorous || n.contains_key("stability") {
                set(n, "stability", Some(Value::from(stability_name(pol))), why);
            }
        }
        Step::Adaptive(safety) => {
            set(n, "dt_over_dt_c", None, why);
            set(n, "stability", None, why);
            set(n, "time_step", Some(Value::from("adaptive")), why);
            set(n, "safety", Some(Value::from(safety)), why);
        }
    }
    for (key, v, default) in [("precision", s.precision.name(), "f64"), ("math", s.math.name(), "libm")] {
        if v != default || n.contains_key(key) {
            set(n, key, Some(Value::from(v)), why);
        }
    }
    if s.damp_rotations || n.contains_key("damp_rotations") {
        set(n, "damp_rotations", Some(Value::from(s.damp_rotations)), why);
    }
}

/// The shear stages of `stages` (from the swept scene's first): the swept scene's rates
/// times the setting's factor, the shear's ξ, α_l and ramp, and a budget for the same
/// simulated time at the advised step and rate.
fn advised_stages(stages: &mut ArrayOfTables, base: &Scene, swept: &Scene, s: &Setting, why: &str) {
    let first = first_shear(swept);
    let budget = (scene_dt(base) / s.step.budgeted_as()) / (s.rates / super::sweep::rate_factor(swept, base)).min(1.0);
    for (i, table) in stages.iter_mut().enumerate().skip(first) {
        let (Some(swept_st), Some(base_st)) = (swept.keys.stages.get(i), base.keys.stages.get(i)) else { continue };
        let mut st = swept_st.clone();
        st.map_rates(|r| r * s.rates);
        let (new, old) = (toml::Value::try_from(&st), toml::Value::try_from(base_st));
        if let (Ok(toml::Value::Table(new)), Ok(toml::Value::Table(old))) = (new, old) {
            for key in ["strain_rate", "shear_rate", "servo_max_rate", "velocity_gradient", "duration"] {
                if let Some(v) = new.get(key).filter(|v| old.get(key) != Some(*v)) {
                    set(table, key, edit_value(v), why);
                }
            }
        }
        if let Some(xi) = s.damping_ratio {
            set(table, "damping_ratio", Some(Value::from(xi)), why);
        }
        // the shear's local damping and ramp, on the stages as the sweep ran them (not in
        // [numerics], which the preparation stages read too)
        if let Some(alpha) = s.local_damping {
            set(table, "local_damping", Some(Value::from(alpha)), why);
        }
        if let Some(r) = s.ramp_strain.filter(|_| st.ramp_strain_mut().is_some()) {
            set(table, "ramp_strain", Some(Value::from(r)), why);
        }
        if let Some(m) = base_st.max_steps().filter(|_| budget > 1.0) {
            let m = ((m as f64) * budget).ceil() as i64;
            set(table, "max_steps", Some(Value::from(m)), "the same simulated time at the advised step and rate");
        }
    }
}
