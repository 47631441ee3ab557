//! Tests of the general (triclinic) cell: rigid rotation, simple shear of an FCC lattice
//! against its affine modulus, flips, velocity gradients against the axial stages.

use super::tests::lattice_world_with;
use super::*;
use crate::hertz_mindlin::ContactLaw;
use crate::mat3::{self, Mat3};
use crate::{Damping, Material, Params, Particle};

/// R·σ·Rᵀ
fn rotate(r: &Mat3, s: &Mat3) -> Mat3 {
    mat3::mul(&mat3::mul(r, s), &mat3::transpose(r))
}

/// max |a − b| over the entries
fn max_diff(a: &Mat3, b: &Mat3) -> f64 {
    let mut m = 0.0f64;
    for r in 0..3 {
        for c in 0..3 {
            m = m.max((a[r][c] - b[r][c]).abs());
        }
    }
    m
}

/// The 216-sphere frictional packing after 600 steps of isotropic compression: contacts with
/// tangential forces, particles still moving (UFR well above 1 %).
fn compressed() -> World<f64, 216, 2048> {
    let mut w = lattice_world_with(Params::default());
    w.run(600).unwrap();
    assert!(w.measure().contacts > 200);
    w.reset_strain_reference();
    w
}

/// Round-off of one step grows through the packing's chaotic dynamics; over the few hundred
/// steps of these tests it stays below 1e-11 of the measures' scale (measured: every test
/// passes at 1e-11). The tolerance is 1e-10 of the scale.
const CHAOS_TOLERANCE: f64 = 1e-10;

#[test]
fn a_rigid_rotation_of_the_cell_changes_nothing() {
    // one packing stepped twice from the same state: held, and spun about an oblique axis by
    // 1.2 rad (300 steps of 4e-3 rad). Every objective measure agrees, and the stress and
    // forces of the spun one are those of the held one turned by the cell's rotation
    // R = F; the contacts (overlaps, tangential forces) are the same.
    let base = compressed();
    let mut held = base.clone();
    let mut spun = base.clone();
    held.set_control(CellControl::fixed()).unwrap();
    let axis = [0.3f64, -0.5, 0.8];
    let norm = mat3::dot(axis, axis).sqrt();
    let rate = 4e-3 / 0.2;
    spun.set_control(CellControl { spin: axis.map(|a| a / norm * rate), ..CellControl::fixed() }).unwrap();
    held.run(300).unwrap();
    spun.run(300).unwrap();
    let r = spun.cell().f;
    // R is a rotation by 1.2 rad
    let orth = max_diff(&mat3::mul(&r, &mat3::transpose(&r)), &mat3::IDENTITY);
    assert!(orth < 1e-12, "{orth}");
    assert!(((mat3::dot([r[0][0], r[1][1], r[2][2]], [1.0; 3]) - 1.0) / 2.0 - 1.2f64.cos()).abs() < 1e-12);
    let (a, b) = (held.measure(), spun.measure());
    let scale = a.p;
    assert!(max_diff(&rotate(&r, &a.stress), &b.stress) < CHAOS_TOLERANCE * scale, "{:?}\n{:?}", a.stress, b.stress);
    assert_eq!(a.contacts, b.contacts);
    assert_eq!(a.sliding, b.sliding);
    assert!((a.max_overlap - b.max_overlap).abs() < CHAOS_TOLERANCE * a.max_overlap);
    assert!((a.elastic - b.elastic).abs() < CHAOS_TOLERANCE * a.elastic);
    assert!((a.kinetic - b.kinetic).abs() < CHAOS_TOLERANCE * a.kinetic.max(1e-3 * a.elastic));
    for x in [a.eps_v, b.eps_v] {
        assert!(x.abs() < 1e-13, "a rotation changes no volume");
    }
    let fscale = (0..held.len()).map(|i| held.force(i).unwrap().norm2().sqrt()).fold(0.0, f64::max);
    for i in 0..held.len() {
        let fa = mat3::apply(&r, held.force(i).unwrap().to_array());
        let fb = spun.force(i).unwrap().to_array();
        for k in 0..3 {
            assert!((fa[k] - fb[k]).abs() < CHAOS_TOLERANCE * fscale, "particle {i}: {fa:?} vs {fb:?}");
        }
    }
}

#[test]
fn pure_shear_as_a_velocity_gradient_is_the_triaxial_stage() {
    // L = diag(r/2, r/2, −r) with the lateral stresses held is the triaxial stage exactly
    let (rate, lateral) = (1e-4, 1e-3);
    let l = [[0.5 * rate, 0.0, 0.0], [0.0, 0.5 * rate, 0.0], [0.0, 0.0, -rate]];
    let by_l = CellControl::from_velocity_gradient(&l, &[(0, 0, lateral), (1, 1, lateral)], 1e-3);
    assert_eq!(by_l, CellControl::triaxial(rate, lateral, 1e-3));
    // and the constant-volume shear as a velocity gradient, in a cell first turned by a rigid
    // rotation (the general form of the step), is the box's turned by the same rotation
    let base = compressed();
    let mut turned = base.clone();
    turned.set_control(CellControl { spin: [0.0, 0.02, 0.01], ..CellControl::fixed() }).unwrap();
    turned.run(200).unwrap();
    let r = turned.cell().f;
    let mut boxed = base.clone();
    boxed.set_control(CellControl::fixed()).unwrap();
    boxed.run(200).unwrap();
    let d = mat3::diag([0.5 * rate, 0.5 * rate, -rate]);
    boxed.set_control(CellControl::from_velocity_gradient(&d, &[], 1e-3)).unwrap();
    turned.set_control(CellControl::from_velocity_gradient(&rotate(&r, &d), &[], 1e-3)).unwrap();
    assert!(!turned.control().is_axial() && boxed.control().is_axial());
    boxed.run(300).unwrap();
    turned.run(300).unwrap();
    let (a, b) = (boxed.measure(), turned.measure());
    assert!(max_diff(&rotate(&r, &a.stress), &b.stress) < CHAOS_TOLERANCE * a.p, "{:?}\n{:?}", a.stress, b.stress);
    assert!((a.eps_v - b.eps_v).abs() < 1e-12 && a.eps_v.abs() < 1e-12);
    assert_eq!(a.contacts, b.contacts);
}

/// An FCC lattice of 4×4×4 cubic cells (256 spheres of radius ½) whose nearest neighbours
/// overlap by `delta`, frictional, undamped.
fn fcc(delta: f64) -> World<f64, 256, 2048> {
    let a = (1.0 - delta) * core::f64::consts::SQRT_2;
    let params = Params { damping: Damping::Ratio(0.0), ..Params::default() };
    let mut w = World::new(params, [4.0 * a; 3]).unwrap();
    let basis = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]];
    for k in 0..64 {
        let c = [(k % 4) as f64, ((k / 4) % 4) as f64, (k / 16) as f64];
        for b in basis {
            let position = [0, 1, 2].map(|m| (c[m] + b[m] + 0.25) * a);
            w.add_particle(Particle { position, radius: 0.5, ..Default::default() }).unwrap();
        }
    }
    w
}

#[test]
fn simple_shear_of_an_fcc_lattice_has_the_affine_modulus() {
    // Every sphere of an FCC lattice is a centre of symmetry, so under a homogeneous strain
    // the forces on it stay balanced and, for shear in a cube plane, so do the torques (the
    // 12 normals n give Σ n × (D·n) = 0): the response is affine. For v_x = γ̇·y the tensor
    // strain is ε_xy = −γ/2 (compression positive), and the contact sums of the servo's
    // module give, per sphere (6 contacts of stiffness k_n, k_t at branch length d, force F_n):
    //   normal and tangential springs: Σ d²·(2k_n·a²b² + k_t·((a² + b²)/2 − 2a²b²)) over the
    //     normals (a, b) = (n_x, n_y) = d²·(k_n + k_t), and τ = −σ_xy gains half of it per γ;
    //   the turn of the existing normal forces: −Σ F_n·d·(n_y² − n_x²·n_y²) = −(3/2)·F_n·d,
    // so G = τ/γ = (N/V)·(d²·(k_n + k_t)/2 − (3/2)·F_n·d). The overlap of a contact changes by
    // γ·d/2 at most, so k_n ∝ √δ makes the response nonlinear by O(γ·d/δ) (5e-4 here): the
    // tolerance is 4·γ·d/δ.
    let delta = 1e-3;
    let mut w = fcc(delta);
    w.prepare().unwrap();
    let m0 = w.measure();
    assert_eq!(m0.contacts, 6 * 256);
    let dt = w.dt();
    let steps = 500u64;
    let gamma = 1e-7;
    w.set_control(CellControl::simple_shear(0, 1, gamma / (steps as f64 * dt), AxisControl::Rate(0.0))).unwrap();
    w.run(steps).unwrap();
    let m = w.measure();
    let g = w.cell().shear_strain()[2];
    assert!((g - gamma).abs() < 1e-6 * gamma, "γ = {g}");
    let tau = |s: &Mat3| -0.5 * (s[0][1] + s[1][0]);
    let measured = (tau(&m.stress) - tau(&m0.stress)) / g;
    let law: ContactLaw<f64> = ContactLaw::new(&Material::default());
    let d = 1.0 - delta;
    let sr = (0.25 * delta).sqrt();
    let (kn, kt) = (law.k_n(sr), law.k_t(sr));
    let f_n = 2.0 / 3.0 * kn * delta;
    let expect = 256.0 / m0.cell.iter().product::<f64>() * (d * d * (kn + kt) / 2.0 - 1.5 * f_n * d);
    let tol = 4.0 * gamma * d / delta;
    assert!(((measured - expect) / expect).abs() < tol, "G = {measured}, affine {expect}");
    // the volume and the other stresses are untouched
    assert!(m.eps_v.abs() < 1e-15);
    assert_eq!(m.contacts, 6 * 256);
}

#[test]
fn flips_change_nothing() {
    // simple shear at constant volume to γ = 0.8: one flip (at γ ≈ 0.51). The same run with
    // flips off (valid while the perpendicular widths stay above twice the cut-off, which
    // they do here) agrees with it to round-off through the flip and after it.
    let base = compressed();
    let mut flipped = base.clone();
    let mut unflipped = base.clone();
    unflipped.params.flip_tilt = f64::INFINITY;
    let ctl = CellControl::simple_shear(0, 1, 2e-3 / 0.2, AxisControl::Rate(0.0));
    flipped.set_control(ctl).unwrap();
    unflipped.set_control(ctl).unwrap();
    let mut counts = crate::EventCounts::default();
    let mut counts_u = crate::EventCounts::default();
    let mut worst = 0.0f64;
    for _ in 0..400 {
        flipped.step_with(&mut counts).unwrap();
        unflipped.step_with(&mut counts_u).unwrap();
        let (a, b) = (flipped.measure(), unflipped.measure());
        worst = worst.max(max_diff(&a.stress, &b.stress) / a.p);
        assert_eq!(a.contacts, b.contacts);
    }
    assert_eq!((counts.flips, counts_u.flips), (1, 0));
    assert!(worst < CHAOS_TOLERANCE, "largest stress difference {worst} of p");
    let s = flipped.cell().shear_strain()[2];
    assert!((s - 0.8).abs() < 1e-12);
    // the flipped cell leans by less than half a side; the other by 0.8
    let h = flipped.cell().h;
    assert!(h[0][1].abs() < 0.5 * h[1][1] && unflipped.cell().h[0][1] > 0.79 * h[1][1]);
}

#[test]
fn a_checkpoint_in_a_sheared_cell_resumes_bit_for_bit() {
    let mut a = compressed();
    a.set_control(CellControl::simple_shear(0, 1, 2e-3 / 0.2, AxisControl::Stress { target: 1e-3, max_rate: 1e-3 }))
        .unwrap();
    a.run(300).unwrap();
    let mut buf = [0u64; 20_000];
    assert!(a.state_words() <= buf.len());
    let used = a.save(&mut buf).unwrap();
    let mut b = lattice_world_with(Params::default());
    b.load(&buf[..used]).unwrap();
    a.run(100).unwrap();
    b.run(100).unwrap();
    assert_eq!(a.checksum(), b.checksum());
    assert_eq!(a.measure(), b.measure());
}
