//! Firmware: runs the shared scene on the Cortex-M4F and reports its checksum over semihosting.
#![no_std]
#![no_main]
#![forbid(unsafe_code)]

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};

#[entry]
fn main() -> ! {
    let outcome = dimdem_cm_scene::world().map_err(|_| ()).and_then(|mut w| dimdem_cm_scene::run(&mut w).map_err(|_| ()));
    match outcome {
        Ok(o) => {
            hprintln!("dimdem-cortex-m checksum={:016x} steps={} p_bits={:016x} flips={}", o.checksum, o.steps, o.p_bits, o.flips);
            hprintln!(
                "dimdem-cortex-m world on the stack: {} B for the scene ({} spheres); World<f32, 1000, 4000> would take {} B",
                dimdem_cm_scene::SceneWorld::BYTES,
                dimdem_cm_scene::N,
                dimdem_core::World::<f32, 1000, 4000, dimdem_core::Libm>::BYTES
            );
            debug::exit(debug::EXIT_SUCCESS);
        }
        Err(()) => {
            hprintln!("dimdem-cortex-m error");
            debug::exit(debug::EXIT_FAILURE);
        }
    }
    loop {}
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {}
}
