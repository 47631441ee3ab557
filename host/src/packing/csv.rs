//! dimdem's packing CSV: first line `# cell LX LY LZ` (a box) or `# cell` with the nine
//! entries of the cell matrix h row by row (a sheared cell: its columns are the cell vectors),
//! then an optional header `x,y,z,r[,vx,vy,vz]`, then one sphere per line with 4 or 7 numbers.

use std::fmt::Write as _;

use dimdem_core::Particle;

use super::Packing;
use crate::error::{bad_at, InputError};

/// The cell of a `# cell` line: its sides, and the matrix when nine numbers were given.
pub(super) type CellLine = ([f64; 3], Option<dimdem_core::Mat3>);

/// Parses a `# cell LX LY LZ` (or nine-number matrix) comment; `Ok(None)` if the line is
/// another comment.
pub(super) fn parse_cell(line: &str, file: &str, n: usize) -> Result<Option<CellLine>, InputError> {
    let body = line.trim_start_matches('#').trim();
    let Some(rest) = body.strip_prefix("cell") else {
        return Ok(None);
    };
    let v: Vec<f64> = rest
        .split([' ', ',', '\t'])
        .filter(|s| !s.is_empty())
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|_| InputError::at(file, Some(n), None, "`# cell` needs three numbers LX LY LZ"))?;
    if v.len() == 9 {
        let m = [[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]];
        return match dimdem_core::Cell::from_matrix(m) {
            Ok(_) => Ok(Some(([v[0], v[4], v[8]], Some(m)))),
            Err(e) => bad_at(file, n, format!("`# cell` matrix: {e}")),
        };
    }
    if v.len() != 3 || v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
        return bad_at(
            file,
            n,
            format!("`# cell` needs three finite numbers > 0 (or the nine of a matrix), got {v:?}"),
        );
    }
    Ok(Some(([v[0], v[1], v[2]], None)))
}

/// Checks one sphere's numbers.
pub(super) fn sphere(v: &[f64], file: &str, n: usize) -> Result<Particle, InputError> {
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return bad_at(file, n, format!("{x} is not a finite number"));
    }
    if v[3] <= 0.0 {
        return bad_at(file, n, format!("radius {} must be > 0", v[3]));
    }
    let vel = if v.len() == 7 { [v[4], v[5], v[6]] } else { [0.0; 3] };
    Ok(Particle { position: [v[0], v[1], v[2]], radius: v[3], velocity: vel, spin: [0.0; 3] })
}

/// Reads a text packing line by line: blank lines are skipped, `#` lines are comments (a
/// `# cell LX LY LZ` one gives the cell), every other line goes to `row`, which returns the
/// sphere's numbers or `None` for a line to skip (a header).
pub(super) fn read_rows(
    text: &str,
    file: &str,
    mut row: impl FnMut(&str, usize) -> Result<Option<Vec<f64>>, InputError>,
) -> Result<Packing, InputError> {
    let mut cell = None;
    let mut matrix = None;
    let mut particles = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let n = k + 1;
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if t.starts_with('#') {
            if let Some((c, m)) = parse_cell(t, file, n)? {
                if cell.is_some() {
                    return bad_at(file, n, "a second `# cell` line: a packing has one cell");
                }
                cell = Some(c);
                matrix = m;
            }
            continue;
        }
        if let Some(v) = row(t, n)? {
            particles.push(sphere(&v, file, n)?);
        }
    }
    if particles.is_empty() {
        return Err(InputError::at(file, None, None, "no sphere in the file"));
    }
    Ok(Packing { cell, matrix, particles })
}

/// Reads dimdem CSV text from `file`.
pub fn read_csv(text: &str, file: &str) -> Result<Packing, InputError> {
    read_rows(text, file, |t, n| {
        if t.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
            let cols: Vec<&str> = t.split(',').map(str::trim).collect();
            if cols != ["x", "y", "z", "r"] && cols != ["x", "y", "z", "r", "vx", "vy", "vz"] {
                return bad_at(file, n, format!("header must be x,y,z,r or x,y,z,r,vx,vy,vz, got {t:?}"));
            }
            return Ok(None);
        }
        let v: Vec<f64> = t.split(',').map(|s| s.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|e| {
            InputError::at(file, Some(n), None, format!("not a number ({e}); a row is x,y,z,r[,vx,vy,vz]"))
        })?;
        if v.len() != 4 && v.len() != 7 {
            return bad_at(file, n, format!("{} columns; a row is x,y,z,r (4) or x,y,z,r,vx,vy,vz (7)", v.len()));
        }
        Ok(Some(v))
    })
}

/// The `# cell` comment line of a packing (with its newline): the nine entries of its matrix
/// row by row when it has one, else its three sides; empty without a cell. Both writers use it,
/// and both readers read it back exactly.
pub(super) fn cell_line(p: &Packing) -> String {
    match (p.matrix, p.cell) {
        (Some(m), _) => {
            let v: Vec<String> = m.iter().flatten().map(|x| x.to_string()).collect();
            format!("# cell {}\n", v.join(" "))
        }
        (None, Some(c)) => format!("# cell {} {} {}\n", c[0], c[1], c[2]),
        (None, None) => String::new(),
    }
}

/// Writes a packing as dimdem CSV (velocities included).
pub fn write_csv(p: &Packing) -> String {
    let mut s = cell_line(p);
    s.push_str("x,y,z,r,vx,vy,vz\n");
    for q in &p.particles {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            q.position[0], q.position[1], q.position[2], q.radius, q.velocity[0], q.velocity[1], q.velocity[2]
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        let p = Packing {
            cell: Some([3.0, 4.5, 5.0]),
            matrix: None,
            particles: vec![
                Particle {
                    position: [0.1, 0.2, 0.30000000000000004],
                    radius: 0.5,
                    velocity: [1e-3, 0.0, -2e-3],
                    spin: [0.0; 3],
                },
                Particle { position: [1.5, 2.5, 3.5], radius: 0.75, ..Default::default() },
            ],
        };
        assert_eq!(read_csv(&write_csv(&p), "p.csv").unwrap(), p);
    }

    #[test]
    fn bad_rows_name_the_line() {
        let table = [
            ("# cell 1 2\n0,0,0,1\n", "p.csv:1: `# cell` needs three"),
            ("# cell 5 5 5\nx,y,z,r\n0,0,0\n", "p.csv:3: 3 columns"),
            ("0,0,0,-1\n", "p.csv:1: radius -1 must be > 0"),
            ("0,0,zero,1\n", "p.csv:1: not a number"),
            ("0,0,0,NaN\n", "p.csv:1: NaN is not a finite number"),
            ("x,y,q\n", "p.csv:1: header must be"),
            ("# nothing\n", "no sphere"),
        ];
        for (t, want) in table {
            let e = read_csv(t, "p.csv").unwrap_err();
            let e = e.to_string();
            assert!(e.contains(want), "{e:?} vs {want:?}");
        }
    }
}
