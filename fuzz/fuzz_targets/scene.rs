//! The scene parser: any text gives a scene or a one-line error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    match dimdem::scene::Scene::parse(text, "fuzz.toml", std::path::PathBuf::new()) {
        Ok(s) => assert!(!s.keys.stages.is_empty()),
        Err(e) => assert!(!e.to_string().contains('\n'), "multi-line error: {e:?}"),
    }
});
