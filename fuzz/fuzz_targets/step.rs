//! The kernel stepping from an arbitrary state and parameters. It must never panic, every
//! failure must be a typed error that leaves the state unchanged, no non-finite value may
//! escape a step, and — the check of the stability bound — with no applied strain and no
//! damping, the energy of an accepted run may not grow beyond a bound of its initial value.
//! And the step on a wider instruction set (AVX2 or AVX-512, whichever the case picks among
//! those the machine has) must give the same bits, and the same refusals, as on the baseline.
#![no_main]

use arbitrary::Arbitrary;
use dimdem_core::{
    AxisControl, CellControl, Damping, Isa, Libm, Material, Params, Particle, StabilityPolicy, TimeStep, World,
};
use libfuzzer_sys::fuzz_target;

/// A number: either mapped into a meaningful range (most cases) or raw (to test rejection).
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Num {
    Unit(u16),
    Raw(f64),
}

impl Num {
    fn range(self, lo: f64, hi: f64) -> f64 {
        match self {
            Num::Unit(u) => lo + (hi - lo) * f64::from(u) / f64::from(u16::MAX),
            Num::Raw(x) => x,
        }
    }
}

#[derive(Arbitrary, Debug)]
struct Sphere {
    pos: [Num; 3],
    radius: Num,
    vel: [Num; 3],
    spin: [Num; 3],
}

#[derive(Arbitrary, Debug)]
enum Axis {
    Rate(Num),
    Stress(Num, Num),
}

#[derive(Arbitrary, Debug)]
struct Case {
    cell: [Num; 3],
    spheres: Vec<Sphere>,
    poisson: Num,
    friction: Num,
    xi: Num,
    dt: Num,
    rigorous: bool,
    skin: Num,
    axes: Option<[Axis; 3]>,
    steps: u8,
    /// which wider instruction set the world runs (the twin runs the baseline)
    isa: u8,
    /// shear components (yz, xz, xy) and the spin of a general cell; last, so that the inputs
    /// of the corpus written before it decode as they did (without: none)
    shear: Option<([Axis; 3], [Num; 3])>,
    /// the damping acts on the spins too (last, as `shear` was: older inputs decode as before,
    /// with the default `false`)
    damp_rotations: bool,
    /// rolling friction μ_r (last, as `damp_rotations`: older inputs decode as before, without)
    rolling: Option<Num>,
    /// restitution e of the contact dashpots (last, as `rolling`: older inputs decode as
    /// before, without)
    restitution: Option<Num>,
}

const N: usize = 12;

fuzz_target!(|c: Case| {
    let cell = [c.cell[0].range(3.0, 8.0), c.cell[1].range(3.0, 8.0), c.cell[2].range(3.0, 8.0)];
    let params = Params {
        material: Material {
            poisson: c.poisson.range(0.0, 0.49),
            friction: c.friction.range(0.0, 1.0),
            rolling_friction: c.rolling.map_or(0.0, |r| r.range(0.0, 0.5)),
            restitution: c.restitution.map_or(1.0, |e| e.range(0.05, 1.0)),
        },
        damping: Damping::Ratio(if c.axes.is_none() { 0.0 } else { c.xi.range(0.0, 1.0) }),
        damp_rotations: c.damp_rotations,
        time_step: TimeStep::Absolute(c.dt.range(0.01, 2.0)),
        policy: if c.rigorous { StabilityPolicy::Rigorous } else { StabilityPolicy::Paper },
        skin: c.skin.range(0.02, 0.3),
        ..Params::default()
    };
    // with room for the rolling histories (used only when μ_r > 0)
    let Ok(mut w) = World::<f64, N, 96, Libm, 96>::new(params, cell) else { return };
    for s in c.spheres.iter().take(N + 2) {
        let q = Particle {
            position: [s.pos[0].range(0.0, cell[0]), s.pos[1].range(0.0, cell[1]), s.pos[2].range(0.0, cell[2])],
            radius: s.radius.range(0.4, 0.8),
            velocity: [s.vel[0].range(-0.05, 0.05), s.vel[1].range(-0.05, 0.05), s.vel[2].range(-0.05, 0.05)],
            spin: [s.spin[0].range(-0.05, 0.05), s.spin[1].range(-0.05, 0.05), s.spin[2].range(-0.05, 0.05)],
        };
        let _ = w.add_particle(q);
    }
    // The energy bound below is a check of the stability bound, which holds for the physical
    // range of friction. With μ ≫ 1 the Coulomb cap never bites and the incremental Mindlin
    // law keeps |F_t| while k_t ∝ √δ → 0 as a contact opens, so the stored energy |F_t|²/2k_t
    // is unbounded: a property of the simplified law (docs/PHYSICS.md §4), not of the step. Such
    // cases are still checked for typed errors, unchanged refused states and finite values.
    let free = c.axes.is_none() && c.shear.is_none() && params.material.friction <= 10.0;
    let control = |a: &Axis, lo: f64| match a {
        Axis::Rate(r) => AxisControl::Rate(r.range(-1e-3, 1e-3)),
        Axis::Stress(t, m) => AxisControl::Stress { target: t.range(lo, 1e-3), max_rate: m.range(1e-5, 1e-2) },
    };
    if c.axes.is_some() || c.shear.is_some() {
        let mut ctl = CellControl::fixed();
        if let Some(axes) = &c.axes {
            ctl.axes = axes.each_ref().map(|a| control(a, 0.0));
        }
        if let Some((shear, spin)) = &c.shear {
            ctl.shear = shear.each_ref().map(|a| control(a, -1e-3));
            ctl.spin = spin.map(|x| x.range(-1e-3, 1e-3));
        }
        let _ = w.set_control(ctl);
    }
    if w.prepare().is_err() {
        return;
    }
    // a twin on the baseline instruction set (where `w` runs AVX2 or AVX-512) must stay
    // bit-identical
    let wide: Vec<Isa> = Isa::ALL.into_iter().skip(1).filter(|i| i.available()).collect();
    if !wide.is_empty() {
        w.set_isa(wide[usize::from(c.isa) % wide.len()]).expect("available");
    }
    let mut twin = w.clone();
    twin.set_isa(Isa::Baseline).expect("the baseline is always available");
    let m0 = w.measure();
    let e0 = m0.kinetic + m0.elastic;
    let mut hertz_regime = m0.max_overlap <= 0.1;
    for _ in 0..c.steps.min(200) {
        let before = w.checksum();
        let result = w.step();
        let twin_result = twin.step();
        assert_eq!(w.checksum(), twin.checksum(), "{} and baseline disagree", w.isa().name());
        // compared as text: a refusal may carry a NaN, which is not equal to itself
        assert_eq!(format!("{result:?}"), format!("{twin_result:?}"), "{} and baseline disagree", w.isa().name());
        match result {
            Err(e) => {
                assert_eq!(w.checksum(), before, "refused step changed the state: {e}");
                let _ = format!("{e}");
                break;
            }
            Ok(()) => {
                for i in 0..w.len() {
                    let p = w.particle(i).unwrap();
                    assert!(
                        p.position.iter().chain(&p.velocity).chain(&p.spin).all(|x| x.is_finite()),
                        "non-finite state"
                    );
                }
                let m = w.measure();
                assert!(m.p.is_finite() && m.ufr.is_finite() && m.kinetic.is_finite() && m.elastic.is_finite());
                hertz_regime &= m.max_overlap <= 0.1;
                if free && hertz_regime {
                    // No applied strain, no damping: an accepted run may lose energy to
                    // friction and gain a little from the Mindlin term, and the leapfrog's
                    // energy error is bounded at a stable step, O((ωΔt)²) of the energy in
                    // contacts: at most doubling it while overlaps stay in the Hertz regime
                    // (δ ≤ 0.1 R). Deeper overlaps are not checked: near coincident centres
                    // the potential has a cone point (the force flips direction within a
                    // step), where no explicit step has a bounded energy error; finiteness
                    // and the refusals are still checked there.
                    let e = m.kinetic + m.elastic;
                    assert!(e <= 2.0 * e0 + 1e-12, "energy grew from {e0} to {e} in accepted steps");
                }
            }
        }
    }
});
