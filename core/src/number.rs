//! How error messages print a number.
//!
//! `f64`'s `Display` never switches to an exponent: 1e300 prints as 301 digits and 1e-300 as
//! 300 zeros. [`Number`] prints the shortest representation that reads back to the same bits,
//! positional for magnitudes in [10⁻⁴, 10¹⁵) (and 0, NaN, ±∞), with an exponent otherwise.
//! A precision applies to either form: `{:.6}` gives `2.000000` or `1.000000e150`.

use core::fmt;

/// An `f64` as messages show it: `0.35`, `1000000000`, `1e300`, `5e-324` (see the module
/// docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Number(pub f64);

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        let positional = a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a);
        match (positional, f.precision()) {
            (true, None) => write!(f, "{}", self.0),
            (true, Some(p)) => write!(f, "{:.*}", p, self.0),
            (false, None) => write!(f, "{:e}", self.0),
            (false, Some(p)) => write!(f, "{:.*e}", p, self.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Buf([u8; 64], usize);
    impl fmt::Write for Buf {
        fn write_str(&mut self, s: &str) -> fmt::Result {
            let end = self.1 + s.len();
            self.0.get_mut(self.1..end).ok_or(fmt::Error)?.copy_from_slice(s.as_bytes());
            self.1 = end;
            Ok(())
        }
    }

    #[test]
    fn positional_in_the_readable_range_exponent_outside() {
        for (x, want) in [
            (0.0, "0"),
            (-0.5, "-0.5"),
            (0.35, "0.35"),
            (1e-4, "0.0001"),
            (9.5e-5, "9.5e-5"),
            (31623.0, "31623"),
            (999999999999999.0, "999999999999999"),
            (1e15, "1e15"),
            (1e300, "1e300"),
            (-1e300, "-1e300"),
            (5e-324, "5e-324"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ] {
            let mut b = Buf([0; 64], 0);
            fmt::write(&mut b, format_args!("{}", Number(x))).expect("fits");
            assert_eq!(core::str::from_utf8(&b.0[..b.1]), Ok(want), "{x:e}");
        }
        // with a precision, in either form
        for (x, want) in [(2.0, "2.000000"), (1e150, "1.000000e150"), (1e-150, "1.000000e-150"), (0.0, "0.000000")] {
            let mut b = Buf([0; 64], 0);
            fmt::write(&mut b, format_args!("{:.6}", Number(x))).expect("fits");
            assert_eq!(core::str::from_utf8(&b.0[..b.1]), Ok(want), "{x:e}");
        }
    }
}
