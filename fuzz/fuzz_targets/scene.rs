//! The scene parser and its preparation: any text gives a scene or a one-line error, never a
//! panic; a parsed scene that generates at most 400 spheres is prepared too (generation,
//! gradations, capacity checks, SI conversion), with the same promise. Scenes that read a
//! packing file are parsed only (the fuzzer would otherwise read the machine's files).
#![no_main]

use dimdem::scene::{ParticleSource, Scene};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    let scene = match Scene::parse(text, "fuzz.toml", std::path::PathBuf::new()) {
        Ok(s) => s,
        Err(e) => {
            assert!(!e.to_string().contains('\n'), "multi-line error: {e:?}");
            return;
        }
    };
    assert!(!scene.keys.stages.is_empty());
    if !matches!(scene.particles, ParticleSource::Generate { count, .. } if count <= 400) {
        return;
    }
    if let Err(e) = dimdem::run::prepare(scene) {
        assert!(!e.to_string().contains('\n'), "multi-line error: {e:?}");
    }
});
