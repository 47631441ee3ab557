//! VTK XML snapshots that ParaView (or meshio, or the `vtk` Python package) opens as they are:
//! `vtk/particles-STEP.vtu`, `vtk/contacts-STEP.vtu`, `vtk/cell-STEP.vtu`, and the collections
//! `particles.pvd`, `contacts.pvd`, `cell.pvd` in the output directory, rewritten after every
//! snapshot (so a run that fails keeps a valid collection).
//!
//! The small subset of the format written by hand: unstructured grids, inline base64 binary
//! data arrays (little-endian, a UInt32 byte count before each), Float64 values.
//! - particles: one vertex per centre (wrapped into the cell, or continuous with
//!   `unwrapped`), point data `radius`, `velocity` (the fluctuating velocity, relative to the
//!   cell's affine flow), `spin`, `force`, `torque`, `coordination` and `displacement` (since
//!   the stage began, minimum image: the affine part of the cell's deformation included; a
//!   flip of a sheared cell re-expresses the stored positions in the new lattice basis, so
//!   neither the displacements nor the unwrapped positions jump);
//! - contacts: one line per touching pair, from i to the nearest image of j, cell data
//!   `normal_force` (magnitude), `tangential_force`, `force` (the whole force on i from j, so
//!   that σ = −(1/V)·Σ force ⊗ (p1 − p0)), `sliding` (1 at the Coulomb cap), `i`, `j`;
//! - cell: one hexahedron, the periodic cell (its corners 1, 3, 4 are the cell vectors).
//!
//! Lengths in L0, forces in E·L0², time in T0 (field `TimeValue`, and `time_s` for SI scenes).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use dimdem_core::mat3;

use crate::view::View;
use serde::{Deserialize, Serialize};

/// What a snapshot series carries from one snapshot to the next (stored in checkpoints, so a
/// resumed run writes the same files).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct VtkState {
    /// fractional positions at the start of the current stage
    pub stage_start: Vec<[f64; 3]>,
    /// the periodic images each particle has crossed into, as of the last snapshot
    pub images: Vec<[i64; 3]>,
    /// fractional positions at the last snapshot
    pub last: Vec<[f64; 3]>,
    /// (step, time in T0) of every snapshot written
    pub snapshots: Vec<(u64, f64)>,
    /// the cell's lattice basis ([`dimdem_core::Cell::basis`]) the fractional positions above
    /// are in (a flip of the cell changes it)
    #[serde(default)]
    pub basis: Option<[[i32; 3]; 3]>,
}

/// The inverse of a unimodular integer matrix (its adjugate, det = ±1).
fn unimodular_inverse(m: &[[i32; 3]; 3]) -> [[i64; 3]; 3] {
    let a = m.map(|r| r.map(i64::from));
    let c = |r: usize, k: usize| {
        let (r1, r2, k1, k2) = ((r + 1) % 3, (r + 2) % 3, (k + 1) % 3, (k + 2) % 3);
        a[r1][k1] * a[r2][k2] - a[r1][k2] * a[r2][k1]
    };
    let det = a[0][0] * c(0, 0) + a[0][1] * c(0, 1) + a[0][2] * c(0, 2);
    let mut inv = [[0i64; 3]; 3];
    for r in 0..3 {
        for k in 0..3 {
            inv[k][r] = c(r, k) * det;
        }
    }
    inv
}

/// A snapshot series in an output directory.
#[derive(Debug)]
pub struct Vtk {
    out: PathBuf,
    unwrapped: bool,
    t0_s: Option<f64>,
    /// the series so far
    pub state: VtkState,
}

const VERTEX: u8 = 1;
const LINE: u8 = 3;
const HEXAHEDRON: u8 = 12;

/// One `<DataArray>` of Float64 values, inline base64 binary.
fn array(name: &str, components: usize, values: &[f64]) -> String {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    data(name, "Float64", components, &bytes)
}

fn data(name: &str, ty: &str, components: usize, bytes: &[u8]) -> String {
    let mut block = (bytes.len() as u32).to_le_bytes().to_vec();
    block.extend_from_slice(bytes);
    let b64 = base64::engine::general_purpose::STANDARD.encode(&block);
    let name = if name.is_empty() { String::new() } else { format!(" Name=\"{name}\"") };
    format!("<DataArray type=\"{ty}\"{name} NumberOfComponents=\"{components}\" format=\"binary\">{b64}</DataArray>\n")
}

fn int64(name: &str, values: impl Iterator<Item = i64>) -> String {
    let bytes: Vec<u8> = values.flat_map(|v| v.to_le_bytes()).collect();
    data(name, "Int64", 1, &bytes)
}

fn types(ty: u8, n: usize) -> String {
    data("types", "UInt8", 1, &vec![ty; n])
}

/// An unstructured grid: `points` (3 per point), cells of `cell_size` points each, consecutive.
fn grid(
    time: f64,
    time_s: Option<f64>,
    points: &[f64],
    cell_size: usize,
    ty: u8,
    point_data: &str,
    cell_data: &str,
) -> String {
    let np = points.len() / 3;
    let nc = np / cell_size;
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt32\">\n<UnstructuredGrid>\n<FieldData>\n");
    let _ = writeln!(
        s,
        "<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{time}</DataArray>"
    );
    if let Some(t) = time_s {
        let _ = writeln!(
            s,
            "<DataArray type=\"Float64\" Name=\"time_s\" NumberOfTuples=\"1\" format=\"ascii\">{t}</DataArray>"
        );
    }
    let _ = writeln!(s, "</FieldData>\n<Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">");
    let _ = write!(s, "<PointData>\n{point_data}</PointData>\n<CellData>\n{cell_data}</CellData>\n");
    let _ = write!(s, "<Points>\n{}</Points>\n<Cells>\n", array("", 3, points));
    s.push_str(&int64("connectivity", 0..np as i64));
    s.push_str(&int64("offsets", (1..=nc as i64).map(|k| k * cell_size as i64)));
    s.push_str(&types(ty, nc));
    s.push_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// A `.pvd` collection of `files` at their times.
fn collection(entries: &[(f64, String)]) -> String {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n<Collection>\n");
    for (t, f) in entries {
        let _ = writeln!(s, "<DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{f}\"/>");
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}

impl Vtk {
    /// A series in `out` (its `vtk/` folder is made); `t0_s` is T0 in seconds for SI scenes;
    /// `state` continues a resumed run's series.
    pub fn create(out: &Path, unwrapped: bool, t0_s: Option<f64>, state: Option<VtkState>) -> std::io::Result<Self> {
        std::fs::create_dir_all(out.join("vtk"))?;
        Ok(Self { out: out.to_path_buf(), unwrapped, t0_s, state: state.unwrap_or_default() })
    }

    /// Copies the snapshots of the series so far from `dir` (the run a resumed one continues),
    /// where they are not in this series' directory already.
    pub fn adopt(&self, dir: &Path) -> std::io::Result<()> {
        for (step, _) in &self.state.snapshots {
            for what in ["particles", "contacts", "cell"] {
                let name = format!("vtk/{what}-{step:09}.vtu");
                let (from, to) = (dir.join(&name), self.out.join(&name));
                if !to.exists() {
                    std::fs::copy(&from, &to)?;
                }
            }
        }
        Ok(())
    }

    /// A stage starts: displacements are measured from here.
    pub fn stage_started(&mut self, w: &dyn View) {
        self.follow_flips(w);
        self.state.stage_start = (0..w.len()).map(|i| w.fractional(i)).collect();
        self.track(w.len());
    }

    /// Re-expresses the stored fractional positions in the cell's present lattice basis when
    /// the cell flipped since they were taken: s' = T·s with T = basis_now·basis_then⁻¹, the
    /// images crossed carried over, so displacements and unwrapped positions go on smoothly.
    fn follow_flips(&mut self, w: &dyn View) {
        let now = w.cell().basis;
        let st = &mut self.state;
        let then = st.basis.unwrap_or(now);
        st.basis = Some(now);
        if then == now {
            return;
        }
        let back = unimodular_inverse(&then);
        let mut t = [[0.0f64; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                t[r][c] = (0..3).map(|k| i64::from(now[r][k]) * back[k][c]).sum::<i64>() as f64;
            }
        }
        for s in st.stage_start.iter_mut() {
            *s = mat3::apply(&t, *s);
        }
        for (last, img) in st.last.iter_mut().zip(st.images.iter_mut()) {
            let u = mat3::apply(&t, [0, 1, 2].map(|k| last[k] + img[k] as f64));
            let l = u.map(|x| x.rem_euclid(1.0));
            *img = [0, 1, 2].map(|k| (u[k] - l[k]).round() as i64);
            *last = l;
        }
    }

    /// Starts tracking the images of `n` particles from the stage's start, unless it does.
    fn track(&mut self, n: usize) {
        let st = &mut self.state;
        if st.last.len() != n {
            st.last = st.stage_start.clone();
            st.images = vec![[0; 3]; n];
        }
    }

    /// Writes the three files of the world's present state and the collections.
    pub fn snapshot(&mut self, w: &dyn View) -> std::io::Result<()> {
        if self.state.stage_start.len() != w.len() {
            self.stage_started(w);
        }
        self.follow_flips(w);
        let (position, displacement) = self.positions(w);
        let time = w.time();
        let time_s = self.t0_s.map(|t0| t0 * time);
        let step = w.steps();
        let name = |what: &str| format!("vtk/{what}-{step:09}.vtu");
        let pd = particle_data(w, &displacement);
        std::fs::write(self.out.join(name("particles")), grid(time, time_s, &position, 1, VERTEX, &pd, ""))?;
        let (pts, cd) = contact_lines(w, &position);
        std::fs::write(self.out.join(name("contacts")), grid(time, time_s, &pts, 2, LINE, "", &cd))?;
        // the cell: a hexahedron (VTK's corner order)
        let corners = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]];
        let h = w.cell().h;
        let cell: Vec<f64> =
            corners.iter().flat_map(|c| mat3::apply(&h, [c[0] as f64, c[1] as f64, c[2] as f64])).collect();
        let volume = array("volume", 1, &[w.cell().volume()]);
        std::fs::write(self.out.join(name("cell")), grid(time, time_s, &cell, 8, HEXAHEDRON, "", &volume))?;
        let st = &mut self.state;
        if st.snapshots.last().is_none_or(|s| s.0 != step) {
            st.snapshots.push((step, time));
        }
        for what in ["particles", "contacts", "cell"] {
            let entries: Vec<(f64, String)> =
                st.snapshots.iter().map(|(k, t)| (*t, format!("vtk/{what}-{k:09}.vtu"))).collect();
            std::fs::write(self.out.join(format!("{what}.pvd")), collection(&entries))?;
        }
        Ok(())
    }

    /// The spheres' positions (wrapped, or unwrapped by the images crossed: a jump of more
    /// than half a cell in s since the last snapshot) and their displacements since the
    /// stage's start (nearest image), both x, y, z per sphere.
    fn positions(&mut self, w: &dyn View) -> (Vec<f64>, Vec<f64>) {
        let n = w.len();
        let h = w.cell().h;
        let st = &mut self.state;
        let mut position = Vec::with_capacity(3 * n);
        let mut displacement = Vec::with_capacity(3 * n);
        for i in 0..n {
            let s = w.fractional(i);
            let (mut d, mut x) = ([0.0; 3], [0.0; 3]);
            for k in 0..3 {
                let jump = s[k] - st.last[i][k];
                st.images[i][k] -= jump.round() as i64;
                let dk = s[k] - st.stage_start[i][k];
                d[k] = dk - dk.round();
                x[k] = if self.unwrapped { s[k] + st.images[i][k] as f64 } else { s[k] };
            }
            displacement.extend(mat3::apply(&h, d));
            position.extend(mat3::apply(&h, x));
            st.last[i] = s;
        }
        (position, displacement)
    }
}

/// The spheres' point data: radius, velocity, spin, force, torque, coordination and the
/// `displacement` since the stage's start.
fn particle_data(w: &dyn View, displacement: &[f64]) -> String {
    let n = w.len();
    let (mut radius, mut velocity, mut spin, mut force, mut torque, mut coordination) =
        (Vec::with_capacity(n), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for i in 0..n {
        let Some(p) = w.particle(i) else { continue };
        radius.push(p.radius);
        velocity.extend(p.velocity);
        spin.extend(p.spin);
        force.extend(w.force(i));
        torque.extend(w.torque(i));
        coordination.push(w.contacts_of(i) as f64);
    }
    [
        array("radius", 1, &radius),
        array("velocity", 3, &velocity),
        array("spin", 3, &spin),
        array("force", 3, &force),
        array("torque", 3, &torque),
        array("coordination", 1, &coordination),
        array("displacement", 3, displacement),
    ]
    .concat()
}

/// The contacts as lines from i (at its `position`) to the nearest image of j, and their cell
/// data: normal, tangential and total force, sliding, i and j.
fn contact_lines(w: &dyn View, position: &[f64]) -> (Vec<f64>, String) {
    let (mut pts, mut fnorm, mut ft, mut fc, mut sliding, mut ij) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    w.for_each_contact(&mut |c| {
        let a = [position[3 * c.i], position[3 * c.i + 1], position[3 * c.i + 2]];
        pts.extend(a);
        pts.extend([a[0] + c.branch[0], a[1] + c.branch[1], a[2] + c.branch[2]]);
        fnorm.push(c.normal_force);
        ft.extend(c.tangential_force);
        fc.extend(c.force);
        sliding.push(f64::from(u8::from(c.sliding)));
        ij.push((c.i as i64, c.j as i64));
    });
    let cd = [
        array("normal_force", 1, &fnorm),
        array("tangential_force", 3, &ft),
        array("force", 3, &fc),
        array("sliding", 1, &sliding),
        int64("i", ij.iter().map(|p| p.0)),
        int64("j", ij.iter().map(|p| p.1)),
    ]
    .concat();
    (pts, cd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_data_array_is_a_byte_count_then_the_values_in_base64() {
        let a = array("x", 1, &[1.0]);
        // 8 as u32 little-endian, then 1.0f64 little-endian: 08000000 000000000000f03f
        let b64 = base64::engine::general_purpose::STANDARD.encode([8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xf0, 0x3f]);
        assert_eq!(
            a,
            format!(
                "<DataArray type=\"Float64\" Name=\"x\" NumberOfComponents=\"1\" format=\"binary\">{b64}</DataArray>\n"
            )
        );
        let c = collection(&[(0.5, "vtk/a.vtu".into())]);
        assert!(c.contains("<DataSet timestep=\"0.5\" group=\"\" part=\"0\" file=\"vtk/a.vtu\"/>"));
    }
}
