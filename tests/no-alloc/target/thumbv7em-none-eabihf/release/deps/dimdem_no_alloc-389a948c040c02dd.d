/work/main/tests/no-alloc/target/thumbv7em-none-eabihf/release/deps/dimdem_no_alloc-389a948c040c02dd.d: src/main.rs

/work/main/tests/no-alloc/target/thumbv7em-none-eabihf/release/deps/dimdem_no_alloc-389a948c040c02dd: src/main.rs

src/main.rs:
