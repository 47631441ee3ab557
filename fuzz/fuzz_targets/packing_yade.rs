//! The Yade text reader: no panic, one-line errors.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    if let Err(e) = dimdem::packing::read_yade(text, "fuzz.txt") {
        assert!(!e.to_string().contains('\n'));
    }
});
