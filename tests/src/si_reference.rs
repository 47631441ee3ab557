//! An independent reference integrator in SI units for a handful of spheres: the same method
//! as the kernel (centred mass damping, simplified Hertz–Mindlin with history, rotations, a
//! fixed periodic cell) written from docs/PHYSICS.md in metres, kilograms and seconds, with an
//! array of structures, all pairs and a map of histories: nothing shared with the kernel.

use std::collections::BTreeMap;

/// A sphere as given: position (m), velocity (m/s), spin (rad/s), radius (m).
pub type Initial = ([f64; 3], [f64; 3], [f64; 3], f64);

/// One sphere in SI units.
#[derive(Debug, Clone, Copy)]
pub struct Body {
    /// position (m)
    pub x: [f64; 3],
    /// velocity (m/s)
    pub v: [f64; 3],
    /// spin (rad/s)
    pub w: [f64; 3],
    /// radius (m)
    pub r: f64,
    f: [f64; 3],
    t: [f64; 3],
}

/// The reference system.
#[derive(Debug, Clone)]
pub struct Reference {
    /// spheres
    pub bodies: Vec<Body>,
    cell: [f64; 3],
    rho: f64,
    e_star: f64,
    g_star: f64,
    mu: f64,
    alpha: f64,
    /// the damping acts on the spins too (default false, the paper's)
    pub damp_rotations: bool,
    dt: f64,
    hist: BTreeMap<(usize, usize), [f64; 3]>,
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Reference {
    /// Spheres (x, v, w, r) in a periodic cell; ρ (kg/m³), E (Pa), ν, μ, ξ, Δt (s).
    #[allow(clippy::too_many_arguments)]
    pub fn new(spheres: &[Initial], cell: [f64; 3], rho: f64, e: f64, nu: f64, mu: f64, xi: f64, dt: f64) -> Self {
        let r_min = spheres.iter().map(|s| s.3).fold(f64::INFINITY, f64::min);
        let g = e / (2.0 * (1.0 + nu));
        let mut s = Self {
            bodies: spheres.iter().map(|&(x, v, w, r)| Body { x, v, w, r, f: [0.0; 3], t: [0.0; 3] }).collect(),
            cell,
            rho,
            e_star: e / (2.0 * (1.0 - nu * nu)),
            g_star: g / (2.0 * (2.0 - nu)),
            mu,
            // α = 2ξ·ω_max, ω_max = √(E/ρ)/R_min (paper eqs. 6, 10)
            alpha: 2.0 * xi * (e / rho).sqrt() / r_min,
            damp_rotations: false,
            dt,
            hist: BTreeMap::new(),
        };
        s.forces(0.0);
        s
    }

    fn mass(&self, r: f64) -> f64 {
        self.rho * 4.0 / 3.0 * core::f64::consts::PI * r * r * r
    }

    /// One step of Δt.
    pub fn step(&mut self) {
        let (dt, h) = (self.dt, 0.5 * self.alpha * self.dt);
        let hw = if self.damp_rotations { h } else { 0.0 };
        for i in 0..self.bodies.len() {
            let m = self.mass(self.bodies[i].r);
            let inertia = 0.4 * m * self.bodies[i].r * self.bodies[i].r;
            let b = &mut self.bodies[i];
            for k in 0..3 {
                b.v[k] = ((1.0 - h) * b.v[k] + dt * b.f[k] / m) / (1.0 + h);
                if self.mu > 0.0 {
                    b.w[k] = ((1.0 - hw) * b.w[k] + dt * b.t[k] / inertia) / (1.0 + hw);
                }
                b.x[k] += dt * b.v[k];
                b.x[k] = b.x[k].rem_euclid(self.cell[k]);
            }
        }
        self.forces(dt);
    }

    fn forces(&mut self, dt: f64) {
        let n = self.bodies.len();
        for b in &mut self.bodies {
            b.f = [0.0; 3];
            b.t = [0.0; 3];
        }
        for i in 0..n {
            for j in i + 1..n {
                let (bi, bj) = (self.bodies[i], self.bodies[j]);
                let mut d = [0.0; 3];
                for k in 0..3 {
                    let mut x = bj.x[k] - bi.x[k];
                    x -= self.cell[k] * (x / self.cell[k]).round();
                    d[k] = x;
                }
                let dist = dot(d, d).sqrt();
                let delta = bi.r + bj.r - dist;
                if delta <= 0.0 {
                    self.hist.remove(&(i, j));
                    continue;
                }
                let nn = [d[0] / dist, d[1] / dist, d[2] / dist];
                let rs = bi.r * bj.r / (bi.r + bj.r);
                let sr = (rs * delta).sqrt();
                let fnorm = 4.0 / 3.0 * self.e_star * sr * delta;
                let mut f = [-fnorm * nn[0], -fnorm * nn[1], -fnorm * nn[2]];
                if self.mu > 0.0 {
                    let kt = 8.0 * self.g_star * sr;
                    let (ai, aj) = (bi.r - delta / 2.0, bj.r - delta / 2.0);
                    let spin = cross(
                        [ai * bi.w[0] + aj * bj.w[0], ai * bi.w[1] + aj * bj.w[1], ai * bi.w[2] + aj * bj.w[2]],
                        nn,
                    );
                    let vrel = [bj.v[0] - bi.v[0] - spin[0], bj.v[1] - bi.v[1] - spin[1], bj.v[2] - bi.v[2] - spin[2]];
                    let vn = dot(vrel, nn);
                    let old = self.hist.get(&(i, j)).copied().unwrap_or([0.0; 3]);
                    let on = dot(old, nn);
                    let mut ft = [old[0] - on * nn[0], old[1] - on * nn[1], old[2] - on * nn[2]];
                    let (o2, p2) = (dot(old, old), dot(ft, ft));
                    if o2 > 0.0 && p2 > 0.0 {
                        let s = (o2 / p2).sqrt();
                        ft = [ft[0] * s, ft[1] * s, ft[2] * s];
                    }
                    for k in 0..3 {
                        ft[k] += kt * dt * (vrel[k] - vn * nn[k]);
                    }
                    let cap = self.mu * fnorm;
                    let t2 = dot(ft, ft);
                    if t2 > cap * cap {
                        let s = cap / t2.sqrt();
                        ft = [ft[0] * s, ft[1] * s, ft[2] * s];
                    }
                    self.hist.insert((i, j), ft);
                    let nxf = cross(nn, ft);
                    for k in 0..3 {
                        f[k] += ft[k];
                        self.bodies[i].t[k] += ai * nxf[k];
                        self.bodies[j].t[k] += aj * nxf[k];
                    }
                }
                for k in 0..3 {
                    self.bodies[i].f[k] += f[k];
                    self.bodies[j].f[k] -= f[k];
                }
            }
        }
    }
}
