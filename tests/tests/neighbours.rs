//! The neighbour list of the hierarchical grid against brute force, at size ratios up to 20,
//! in boxes and tilted cells (the list's promise: docs/PHYSICS.md §6, core/src/neighbors).

use std::collections::BTreeSet;

use dimdem_core::{Backend, Cell, Libm, Params, Particle, Real, World, MAX_NEIGHBOURS};
use dimdem_tests::prop::runner;
use dimdem_tests::SplitMix64;
use proptest::prelude::*;

const N: usize = 600;
const P: usize = 40 * N;

/// Spheres in a periodic cell: the cell matrix (rows) and the particles.
#[derive(Debug, Clone)]
struct Scene {
    h: [[f64; 3]; 3],
    spheres: Vec<Particle>,
}

/// A random gradation: `n` radii log-uniform in [0.5, 0.5·ratio], centres uniform (overlaps
/// allowed: the list does not care), solid fraction `phi` of the cell, the cell tilted by up
/// to `tilt` of a side in each off-diagonal entry and enlarged until every perpendicular width
/// is twice the largest cut-off (the kernel's minimum-image condition).
fn gradation_scene() -> impl Strategy<Value = Scene> {
    (2usize..400, 0.0f64..1.0, 0.02f64..0.35, 0.0f64..0.45, any::<u64>(), any::<bool>()).prop_map(
        |(n, lr, phi, tilt, seed, tilted)| {
            let ratio = 20f64.powf(lr);
            let mut rng = SplitMix64(seed);
            let radii: Vec<f64> = (0..n).map(|_| 0.5 * ratio.powf(rng.uniform())).collect();
            let vs: f64 = radii.iter().map(|&r| dimdem_core::sphere_mass(r)).sum();
            let r_max = radii.iter().fold(0.0f64, |a, &b| a.max(b));
            let need = 2.0 * (2.0 * r_max + Params::default().skin) * 1.01;
            let mut side = (vs / phi).cbrt();
            let t = if tilted { tilt } else { 0.0 };
            let shape = [[1.0, t, -0.5 * t], [0.0, 1.0, 0.7 * t], [0.0, 0.0, 1.0]];
            loop {
                let h = shape.map(|row| row.map(|x| x * side));
                let w = Cell::from_matrix(h).expect("a valid cell").widths();
                if w.iter().all(|&x| x >= need) {
                    let spheres = radii
                        .iter()
                        .map(|&r| {
                            let s = [rng.uniform(), rng.uniform(), rng.uniform()];
                            let x = [0, 1, 2].map(|k| h[k][0] * s[0] + h[k][1] * s[1] + h[k][2] * s[2]);
                            Particle { position: x, radius: r, ..Default::default() }
                        })
                        .collect();
                    return Scene { h, spheres };
                }
                side *= 1.1;
            }
        },
    )
}

fn world<R: Real, const N: usize, const P: usize>(scene: &Scene) -> Box<World<R, N, P, Libm>>
where
    Libm: Backend<R>,
{
    let mut slot = Box::<World<R, N, P, Libm>>::new_uninit();
    World::new_in_place_with_cell(&mut slot, Params::default(), Cell::from_matrix(scene.h).unwrap()).unwrap();
    // SAFETY: `new_in_place_with_cell` returned Ok, so the slot is fully initialised.
    #[allow(unsafe_code)]
    let mut w = unsafe { slot.assume_init() };
    for q in &scene.spheres {
        w.add_particle(*q).unwrap();
    }
    w.prepare().unwrap();
    w
}

/// Every pair within R_i + R_j + skin, by the kernel's own minimum image h·wrap(s_j − s_i)
/// on its own fractional centres (so that the comparison is exact, not within round-off).
fn brute_force<const N: usize, const P: usize>(w: &World<f64, N, P, Libm>) -> BTreeSet<(usize, usize)> {
    let h = w.cell().h;
    let wrap = |d: f64| d - if d > 0.5 { 1.0 } else { 0.0 } + if d < -0.5 { 1.0 } else { 0.0 };
    let skin = w.params().skin;
    let n = w.len();
    let s: Vec<[f64; 3]> = (0..n).map(|i| w.fractional(i).unwrap().to_array()).collect();
    let r: Vec<f64> = (0..n).map(|i| w.particle(i).unwrap().radius).collect();
    let mut set = BTreeSet::new();
    for i in 0..n {
        for j in i + 1..n {
            let ds = [0, 1, 2].map(|k| wrap(s[j][k] - s[i][k]));
            let d = [0, 1, 2].map(|k| h[k][0] * ds[0] + h[k][1] * ds[1] + h[k][2] * ds[2]);
            let cut = r[i] + r[j] + skin;
            if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut {
                set.insert((i, j));
            }
        }
    }
    set
}

/// The listed pairs as (lower index, higher index), checking on the way that each is in the
/// row of the particle of lower rank (⌊log₂ R⌋, then index) and listed once.
fn listed<const N: usize, const P: usize>(
    w: &World<f64, N, P, Libm>,
) -> Result<BTreeSet<(usize, usize)>, TestCaseError> {
    let class = |i: usize| w.particle(i).unwrap().radius.log2().floor() as i64;
    let mut set = BTreeSet::new();
    let mut err = None;
    w.for_each_listed_pair(|i, j| {
        if (class(i), i) >= (class(j), j) {
            err.get_or_insert(format!("pair ({i}, {j}) in the row of the higher rank"));
        }
        if !set.insert((i.min(j), i.max(j))) {
            err.get_or_insert(format!("pair ({i}, {j}) listed twice"));
        }
    });
    match err {
        Some(e) => Err(TestCaseError::fail(e)),
        None => Ok(set),
    }
}

#[test]
fn the_list_equals_brute_force_at_size_ratios_up_to_20() {
    runner(96)
        .run(&gradation_scene(), |scene| {
            let w = world::<f64, N, P>(&scene);
            let (got, want) = (listed(&w)?, brute_force(&w));
            prop_assert_eq!(got.len(), want.len());
            prop_assert!(got == want);
            Ok(())
        })
        .unwrap();
}

/// In f32 the pair test and the fractional centres round at ≈ 1e-7, so the list is compared
/// with brute force in f64 on the world's own (f32) centres within a band of 1e-4 of the
/// cut-off: every pair clearly inside is listed (the grid's search boxes miss none), and every
/// listed pair is within the cut-off up to that band.
#[test]
fn an_f32_list_holds_every_pair_within_the_cut_off() {
    runner(48)
        .run(&gradation_scene(), |scene| {
            let w = world::<f32, N, P>(&scene);
            let h = w.cell().h;
            let skin = w.params().skin;
            let n = w.len();
            let s: Vec<[f64; 3]> = (0..n).map(|i| w.fractional(i).unwrap().to_array().map(f64::from)).collect();
            let r: Vec<f64> = (0..n).map(|i| w.particle(i).unwrap().radius).collect();
            let wrap = |d: f64| d - d.round();
            let ratio = |i: usize, j: usize| {
                let ds = [0, 1, 2].map(|k| wrap(s[j][k] - s[i][k]));
                let d = [0, 1, 2].map(|k| h[k][0] * ds[0] + h[k][1] * ds[1] + h[k][2] * ds[2]);
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() / (r[i] + r[j] + skin)
            };
            let mut got = BTreeSet::new();
            w.for_each_listed_pair(|i, j| {
                got.insert((i.min(j), i.max(j)));
            });
            for &(i, j) in &got {
                prop_assert!(ratio(i, j) < 1.0 + 1e-4, "pair ({}, {}) listed at {} of its cut-off", i, j, ratio(i, j));
            }
            for i in 0..n {
                for j in i + 1..n {
                    if ratio(i, j) < 1.0 - 1e-4 {
                        prop_assert!(
                            got.contains(&(i, j)),
                            "pair ({}, {}) at {} of its cut-off not listed",
                            i,
                            j,
                            ratio(i, j)
                        );
                    }
                }
            }
            Ok(())
        })
        .unwrap();
}

/// A sphere twenty times larger than its neighbours, with far more small partners within the
/// cut-off than one row may hold: they are listed in their own rows, and the list is complete.
#[test]
fn a_large_sphere_has_thousands_of_partners() {
    let big = 10.0;
    let mut rng = SplitMix64(17);
    let side = 2.0 * (2.0 * big + 0.1) * 1.01;
    let mut spheres = vec![Particle { position: [side / 2.0; 3], radius: big, ..Default::default() }];
    // small spheres on the big one's surface, 0.1 out (within the cut-off R + r + skin)
    while spheres.len() < 1500 {
        let v = [rng.normal(), rng.normal(), rng.normal()];
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let at = big + 0.5 + 0.05;
        let x = [0, 1, 2].map(|k| side / 2.0 + at * v[k] / l);
        spheres.push(Particle { position: x, radius: 0.5, ..Default::default() });
    }
    let scene = Scene { h: [[side, 0.0, 0.0], [0.0, side, 0.0], [0.0, 0.0, side]], spheres };
    let w = world::<f64, 1500, 30_000>(&scene);
    let mut partners_of_big = 0usize;
    w.for_each_listed_pair(|i, j| partners_of_big += usize::from(i == 0 || j == 0));
    assert!(partners_of_big > 10 * MAX_NEIGHBOURS, "{partners_of_big}");
    assert_eq!(listed(&w).unwrap(), brute_force(&w));
}

/// A well-graded sieve curve over a size ratio of 20 (five size classes, so five grid levels),
/// compressed isotropically from a loose random packing: the same bits with every instruction
/// set the machine has, and twice in a row.
#[test]
fn wide_gradation_runs_are_bit_identical_across_instruction_sets_and_twice() {
    use dimdem::packing::{generate, Distribution, Gradation};
    use dimdem_core::{CellControl, Isa};
    let g = Gradation::new(&[1.0, 2.0, 5.0, 10.0, 20.0], &[0.0, 10.0, 40.0, 75.0, 100.0]).unwrap();
    let dist = Distribution::Gradation(g);
    // the fewest spheres that hold a periodic cell of the largest (the generator says how many)
    let mut count = 2000;
    let p = loop {
        match generate(count, &dist, 0.3, 5, 0.1) {
            Ok(p) => break p,
            Err(_) if count < 20_000 => count += count / 2,
            Err(e) => panic!("{e}"),
        }
    };
    assert!(p.r_max() / p.r_min() > 10.0, "a wide gradation: {}", p.r_max() / p.r_min());
    let side = p.cell.unwrap()[0];
    let scene = Scene { h: [[side, 0.0, 0.0], [0.0, side, 0.0], [0.0, 0.0, side]], spheres: p.particles };
    let run = |isa: Isa| {
        let mut w = world::<f64, 20_000, 80_000>(&scene);
        w.set_isa(isa).unwrap();
        w.set_control(CellControl::isotropic(1e-3, 1e-3)).unwrap();
        w.run(400).unwrap();
        (w.checksum(), w.measure().contacts)
    };
    let (base, contacts) = run(Isa::Baseline);
    assert!(contacts > 100, "the run must exercise contacts: {contacts}");
    assert_eq!(run(Isa::Baseline).0, base, "twice in a row");
    for isa in Isa::ALL {
        if isa.available() {
            assert_eq!(run(isa).0, base, "{isa:?}");
        } else {
            eprintln!("SKIPPED {isa:?}: this machine lacks it, its step was not compared");
        }
    }
}
