//! The Yade text reader: no panic, one-line errors; what it reads, `write_yade` writes back so
//! that it reads the same packing again.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    match dimdem::packing::read_yade(text, "fuzz.txt") {
        Ok(p) => {
            let again =
                dimdem::packing::read_yade(&dimdem::packing::write_yade(&p), "again.txt").expect("own output reads back");
            assert_eq!(again, p);
        }
        Err(e) => assert!(!e.to_string().contains('\n')),
    }
});
