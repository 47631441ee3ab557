//! Links the whole kernel (construction, stepping, measuring) into a `#![no_std]` binary with
//! no allocator and no runtime. It is never run: linking is the proof (see `.ci/run`).
#![no_std]
#![no_main]

use core::hint::black_box;
use dimdem_core::{CellControl, Params, Particle, World};

fn run() -> u64 {
    let Ok(mut w) = World::<f32, 64, 512>::new(Params::default(), [9.0, 9.0, 9.0]) else { return 0 };
    for k in 0..64u32 {
        let (x, y, z) = ((k % 4) as f64, ((k / 4) % 4) as f64, (k / 16) as f64);
        let q = Particle { position: [2.2 * x, 2.2 * y, 2.2 * z], radius: 0.5 + 0.01 * (k % 7) as f64, ..Default::default() };
        if w.add_particle(black_box(q)).is_err() {
            return 1;
        }
    }
    if w.set_control(CellControl::isotropic(1e-4, 1e-3)).is_err() {
        return 2;
    }
    for _ in 0..black_box(100) {
        if w.step().is_err() {
            return 3;
        }
    }
    let m = w.measure();
    black_box(m.p);
    w.checksum()
}

/// Entry point (the link proof only needs a root that reaches the kernel).
#[no_mangle]
pub extern "C" fn _start() -> ! {
    black_box(run());
    loop {}
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
