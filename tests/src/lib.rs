//! Shared helpers of the integration tests: a deterministic random generator, a random loose
//! packing generator, a dense symmetric eigen-solver and the stiffness matrix of an assembly.

use dimdem_core::{Material, Particle};

pub mod eigen;
pub mod prop;
pub mod si_reference;
pub mod stats;

pub use dimdem::packing::SplitMix64;

/// A loose random packing: `n` spheres with radii uniform in [r_min, r_max] in a cubic periodic
/// cell of solid fraction `phi` (the host's generator, random sequential addition). Returns the
/// cell side and the particles (at rest).
pub fn loose_packing(n: usize, r_min: f64, r_max: f64, phi: f64, seed: u64) -> (f64, Vec<Particle>) {
    let d = dimdem::packing::Distribution::Uniform { min: r_min, max: r_max };
    let p = dimdem::packing::generate(n, &d, phi, seed, 0.1).expect("loose packing");
    (p.cell.expect("generated packings have a cell")[0], p.particles)
}

/// Highest eigenfrequency ω_max = √λ_max(M^{-1/2} K M^{-1/2}) of spheres at rest, over three
/// translations and three rotations each, with the tangent stiffness of the simplified
/// Hertz–Mindlin law (k_n along n, k_t across it, on the relative displacement of the contact
/// points), computed densely and independently of the kernel. `frictional = false` drops the
/// tangential springs and the rotations. Positions are real, in a periodic cubic cell of side
/// `cell`.
pub fn true_omega_max(parts: &[Particle], cell: [f64; 3], m: &Material, frictional: bool) -> f64 {
    let (a, size) = scaled_stiffness(parts, cell, m, frictional);
    let e = eigen::symmetric_eigenvalues(a, size);
    e.into_iter().fold(0.0f64, f64::max).sqrt()
}

/// Whether the highest eigenfrequency of the same assembly as [`true_omega_max`] is below
/// `omega`: whether ω²·I − M^{-1/2} K M^{-1/2} is positive definite, decided by one LDLᵀ
/// factorisation ([`eigen::positive_definite`]), an O(n³/6) test where the eigen-solve takes
/// many sweeps of O(n³).
pub fn omega_max_below(parts: &[Particle], cell: [f64; 3], m: &Material, frictional: bool, omega: f64) -> bool {
    let (mut a, size) = scaled_stiffness(parts, cell, m, frictional);
    for (k, x) in a.iter_mut().enumerate() {
        *x = if k % (size + 1) == 0 { omega * omega - *x } else { -*x };
    }
    eigen::positive_definite(a, size)
}

/// Whether the explicit step Δt̃ is stable for the same assembly as [`true_omega_max`] with the
/// contact dashpots of `m.restitution` (written here independently of the kernel: c = η·√(k·m*),
/// η = −2·√(5/6)·ln e/√(ln²e + π²), on the normal and the tangential stiffness), every force
/// scaled by up to `scale` (1 + α_l with local damping, else 1): whether
/// λ_max(scale·(Δt̃²A + 2Δt̃D)) < 4, A and D the mass-scaled stiffness and damping, i.e. whether
/// (2/Δt̃)²·I − scale·(A + (2/Δt̃)·D) is positive definite (one LDLᵀ factorisation). The energy
/// of the lagged scheme is then positive definite and never grows (docs/PHYSICS.md §3). Without
/// dashpots it is `omega_max_below(…, 2/(Δt̃·√scale))`.
pub fn explicit_step_stable(
    parts: &[Particle],
    cell: [f64; 3],
    m: &Material,
    frictional: bool,
    dt: f64,
    scale: f64,
) -> bool {
    let (mut a, size) = scaled_operator(parts, cell, m, frictional, 2.0 / dt);
    let w2 = (2.0 / dt) * (2.0 / dt);
    for (k, x) in a.iter_mut().enumerate() {
        *x = if k % (size + 1) == 0 { w2 - scale * *x } else { -scale * *x };
    }
    eigen::positive_definite(a, size)
}

/// The mass-scaled stiffness M^{-1/2} K M^{-1/2} of [`true_omega_max`] (row-major) and its
/// size.
fn scaled_stiffness(parts: &[Particle], cell: [f64; 3], m: &Material, frictional: bool) -> (Vec<f64>, usize) {
    scaled_operator(parts, cell, m, frictional, 0.0)
}

/// M^{-1/2}·(K + `viscous`·C)·M^{-1/2}, C the dashpots' damping matrix (built as K, with c_n and
/// c_t in place of k_n and k_t), and its size.
fn scaled_operator(
    parts: &[Particle],
    cell: [f64; 3],
    m: &Material,
    frictional: bool,
    viscous: f64,
) -> (Vec<f64>, usize) {
    let n = parts.len();
    let dof = if frictional { 6 } else { 3 };
    let size = dof * n;
    let mut k = vec![0.0; size * size];
    let (es, gs) = (m.e_star(), m.g_star());
    for i in 0..n {
        for j in i + 1..n {
            let (pi, pj) = (&parts[i], &parts[j]);
            let mut d = [0.0; 3];
            for a in 0..3 {
                let mut x = pj.position[a] - pi.position[a];
                x -= cell[a] * (x / cell[a]).round();
                d[a] = x;
            }
            let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let delta = pi.radius + pj.radius - dist;
            if delta <= 0.0 {
                continue;
            }
            let nrm = [d[0] / dist, d[1] / dist, d[2] / dist];
            let rs = pi.radius * pj.radius / (pi.radius + pj.radius);
            let kn = 2.0 * es * (rs * delta).sqrt();
            let kt = if frictional { 8.0 * gs * (rs * delta).sqrt() } else { 0.0 };
            // the dashpots: c = η·√(k·m*) (Tsuji et al. 1992)
            let (mi, mj) = (dimdem_core::sphere_mass(pi.radius), dimdem_core::sphere_mass(pj.radius));
            let m_star = mi * mj / (mi + mj);
            let eta = if m.restitution < 1.0 {
                let l = m.restitution.ln();
                -2.0 * (5.0f64 / 6.0).sqrt() * l / (l * l + core::f64::consts::PI * core::f64::consts::PI).sqrt()
            } else {
                0.0
            };
            let (kn_el, kn, kt) =
                (kn, kn + viscous * eta * (kn * m_star).sqrt(), kt + viscous * eta * (kt * m_star).sqrt());
            let (ai, aj) = (pi.radius - delta / 2.0, pj.radius - delta / 2.0);
            // B: Δ = u_j − u_i − (a_i θ_i + a_j θ_j) × n ; [θ×n]_r = ε_rst θ_s n_t
            let mut b = vec![[0.0f64; 3]; 2 * dof]; // columns: (dof index within the pair) → 3-vector
            for r in 0..3 {
                b[r][r] = -1.0; // u_i
                b[dof + r][r] = 1.0; // u_j
            }
            if frictional {
                // −a θ × n : column for θ_s has components −a·(e_s × n)
                for s in 0..3 {
                    let mut e = [0.0; 3];
                    e[s] = 1.0;
                    let c =
                        [e[1] * nrm[2] - e[2] * nrm[1], e[2] * nrm[0] - e[0] * nrm[2], e[0] * nrm[1] - e[1] * nrm[0]];
                    for r in 0..3 {
                        b[3 + s][r] = -ai * c[r];
                        b[dof + 3 + s][r] = -aj * c[r];
                    }
                }
            }
            // K_c = k_n nnᵀ + k_t (I − nnᵀ)
            let mut kc = [[0.0; 3]; 3];
            for r in 0..3 {
                for s in 0..3 {
                    let nn = nrm[r] * nrm[s];
                    kc[r][s] = kn * nn + kt * ((r == s) as u8 as f64 - nn);
                }
            }
            let global = |l: usize| if l < dof { i * dof + l } else { j * dof + (l - dof) };
            for l1 in 0..2 * dof {
                let kb: Vec<f64> = (0..3).map(|r| (0..3).map(|s| kc[r][s] * b[l1][s]).sum()).collect();
                for l2 in 0..2 * dof {
                    let v: f64 = (0..3).map(|r| b[l2][r] * kb[r]).sum();
                    k[global(l2) * size + global(l1)] += v;
                }
            }
            if frictional && m.rolling_friction > 0.0 {
                // rolling: k_r·(I − nnᵀ) on θ_i − θ_j, k_r = 2.25·μ_r²·R*²·k_n
                let kr = 2.25 * m.rolling_friction * m.rolling_friction * rs * rs * kn_el;
                for r in 0..3 {
                    for s in 0..3 {
                        let p = kr * ((r == s) as u8 as f64 - nrm[r] * nrm[s]);
                        let (ti, tj) = (i * dof + 3, j * dof + 3);
                        k[(ti + r) * size + ti + s] += p;
                        k[(tj + r) * size + tj + s] += p;
                        k[(ti + r) * size + tj + s] -= p;
                        k[(tj + r) * size + ti + s] -= p;
                    }
                }
            }
        }
    }
    // M^{-1/2} K M^{-1/2}
    let inv_sqrt_mass = |g: usize| {
        let p = &parts[g / dof];
        let m = if g % dof < 3 { dimdem_core::sphere_mass(p.radius) } else { dimdem_core::sphere_inertia(p.radius) };
        1.0 / m.sqrt()
    };
    for r in 0..size {
        for c in 0..size {
            k[r * size + c] *= inv_sqrt_mass(r) * inv_sqrt_mass(c);
        }
    }
    (k, size)
}
