//! The dimdem CSV packing reader: no panic; what it reads, it writes back identically.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    match dimdem::packing::read_csv(text, "fuzz.csv") {
        Ok(p) => {
            let again =
                dimdem::packing::read_csv(&dimdem::packing::write_csv(&p), "again.csv").expect("own output reads back");
            assert_eq!(again, p);
        }
        Err(e) => assert!(!e.to_string().contains('\n')),
    }
});
