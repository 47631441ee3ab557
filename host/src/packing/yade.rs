//! Yade's text export of spheres (`x y z r` per line, `#` comments), e.g. from
//! `yade.export.text()`. A `# cell LX LY LZ` comment is honoured; otherwise the scene gives
//! the cell.

use super::csv::read_rows;
use super::Packing;
use crate::error::{bad_at, InputError};

/// Reads Yade text from `file`.
pub fn read_yade(text: &str, file: &str) -> Result<Packing, InputError> {
    read_rows(text, file, |t, n| {
        let v: Vec<f64> = t
            .split_whitespace()
            .map(str::parse::<f64>)
            .collect::<Result<_, _>>()
            .map_err(|e| InputError::at(file, Some(n), None, format!("not a number ({e}); a line is `x y z r`")))?;
        if v.len() != 4 {
            return bad_at(file, n, format!("{} numbers; a line is `x y z r`", v.len()));
        }
        Ok(Some(v))
    })
}

/// Writes a packing in Yade's text format (`yade.export.text`, read back by `ymport.text`):
/// a `# x y z r` header, the `# cell` comment when the cell is known (its sides, or the nine
/// entries of a sheared cell's matrix, which Yade skips as a comment and dimdem reads back),
/// one sphere per line.
pub fn write_yade(p: &Packing) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("# x y z r\n");
    s.push_str(&super::csv::cell_line(p));
    for q in &p.particles {
        let _ = writeln!(s, "{} {} {} {}", q.position[0], q.position[1], q.position[2], q.radius);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_yade_export() {
        let t = "# x y z r\n0.1 0.2 0.3 0.05\n\n1 1 1 0.06\n";
        let p = read_yade(t, "y.txt").unwrap();
        assert_eq!(p.particles.len(), 2);
        assert_eq!(p.cell, None);
        assert_eq!(p.particles[1].radius, 0.06);
        assert!(read_yade("1 2 3\n", "y.txt").unwrap_err().to_string().contains("y.txt:1: 3 numbers"));
        // what write_yade writes reads back exactly, cell included
        let p = Packing { cell: Some([3.0, 4.5, 0.1 + 0.2]), matrix: None, ..read_yade(t, "y.txt").unwrap() };
        assert_eq!(read_yade(&write_yade(&p), "w.txt").unwrap(), p);
        // and so does a sheared cell's matrix, in the `# cell` comment (found by the fuzzer: it
        // was read, then written as its diagonal only)
        let t = "# cell 10 1 0 0.1 1 1 0 0.1 1\n0 0.1 1 1\n";
        let p = read_yade(t, "y.txt").unwrap();
        assert!(p.matrix.is_some());
        assert_eq!(read_yade(&write_yade(&p), "w.txt").unwrap(), p);
    }
}
