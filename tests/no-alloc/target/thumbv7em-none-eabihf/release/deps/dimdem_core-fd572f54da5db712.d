/work/main/tests/no-alloc/target/thumbv7em-none-eabihf/release/deps/dimdem_core-fd572f54da5db712.d: /work/main/core/src/lib.rs /work/main/core/src/cell.rs /work/main/core/src/control.rs /work/main/core/src/error.rs /work/main/core/src/hertz_mindlin.rs /work/main/core/src/integrate.rs /work/main/core/src/material.rs /work/main/core/src/math.rs /work/main/core/src/measure.rs /work/main/core/src/neighbors.rs /work/main/core/src/observer.rs /work/main/core/src/particles.rs /work/main/core/src/real.rs /work/main/core/src/scales.rs /work/main/core/src/stability.rs /work/main/core/src/vec3.rs /work/main/core/src/world.rs

/work/main/tests/no-alloc/target/thumbv7em-none-eabihf/release/deps/libdimdem_core-fd572f54da5db712.rlib: /work/main/core/src/lib.rs /work/main/core/src/cell.rs /work/main/core/src/control.rs /work/main/core/src/error.rs /work/main/core/src/hertz_mindlin.rs /work/main/core/src/integrate.rs /work/main/core/src/material.rs /work/main/core/src/math.rs /work/main/core/src/measure.rs /work/main/core/src/neighbors.rs /work/main/core/src/observer.rs /work/main/core/src/particles.rs /work/main/core/src/real.rs /work/main/core/src/scales.rs /work/main/core/src/stability.rs /work/main/core/src/vec3.rs /work/main/core/src/world.rs

/work/main/tests/no-alloc/target/thumbv7em-none-eabihf/release/deps/libdimdem_core-fd572f54da5db712.rmeta: /work/main/core/src/lib.rs /work/main/core/src/cell.rs /work/main/core/src/control.rs /work/main/core/src/error.rs /work/main/core/src/hertz_mindlin.rs /work/main/core/src/integrate.rs /work/main/core/src/material.rs /work/main/core/src/math.rs /work/main/core/src/measure.rs /work/main/core/src/neighbors.rs /work/main/core/src/observer.rs /work/main/core/src/particles.rs /work/main/core/src/real.rs /work/main/core/src/scales.rs /work/main/core/src/stability.rs /work/main/core/src/vec3.rs /work/main/core/src/world.rs

/work/main/core/src/lib.rs:
/work/main/core/src/cell.rs:
/work/main/core/src/control.rs:
/work/main/core/src/error.rs:
/work/main/core/src/hertz_mindlin.rs:
/work/main/core/src/integrate.rs:
/work/main/core/src/material.rs:
/work/main/core/src/math.rs:
/work/main/core/src/measure.rs:
/work/main/core/src/neighbors.rs:
/work/main/core/src/observer.rs:
/work/main/core/src/particles.rs:
/work/main/core/src/real.rs:
/work/main/core/src/scales.rs:
/work/main/core/src/stability.rs:
/work/main/core/src/vec3.rs:
/work/main/core/src/world.rs:
