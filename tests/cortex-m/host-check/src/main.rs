//! The same scene on the host, with the step on the baseline instruction set and on every
//! other one this machine has (AVX2, AVX-512); also prints the footprints the README quotes.
use dimdem_core::{Isa, Libm, World};

fn main() {
    let mut w = Box::new(dimdem_cm_scene::world().expect("scene world"));
    w.set_isa(Isa::Baseline).expect("the baseline is always available");
    let o = dimdem_cm_scene::run(&mut w).expect("scene runs");
    println!("dimdem-host checksum={:016x} steps={} p_bits={:016x} flips={}", o.checksum, o.steps, o.p_bits, o.flips);
    // every other instruction set this machine has (the world's default, `Isa::best`, last)
    for isa in Isa::ALL.into_iter().skip(1) {
        if !isa.available() {
            println!("dimdem-host-{} SKIPPED: this machine lacks it, its step was not compared", isa.name());
            continue;
        }
        let mut b = Box::new(dimdem_cm_scene::world().expect("scene world"));
        b.set_isa(isa).expect("available");
        let ob = dimdem_cm_scene::run(&mut b).expect("scene runs");
        println!("dimdem-host-{} checksum={:016x}", isa.name(), ob.checksum);
    }
    println!(
        "footprint: scene world {} B; World<f32, 1000, 4000> {} B ({:.1} KiB); World<f64, 1000, 4000> {} B",
        dimdem_cm_scene::SceneWorld::BYTES,
        World::<f32, 1000, 4000, Libm>::BYTES,
        World::<f32, 1000, 4000, Libm>::BYTES as f64 / 1024.0,
        World::<f64, 1000, 4000, Libm>::BYTES
    );
}
