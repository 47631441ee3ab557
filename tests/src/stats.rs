//! Sample statistics the tests bound their assertions by: the least-squares slope of a series
//! and its standard error (the mean and its standard error are the sweep's,
//! `dimdem::sweep::ensemble::stat`).

/// Least-squares slope b of y = a + b·x and its standard error
/// √(Σr²/(n − 2) / Σ(x − x̄)²), r the residuals.
pub fn slope_se(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = sxy / sxx;
    let rss: f64 = x.iter().zip(y).map(|(a, b)| (b - my - slope * (a - mx)).powi(2)).sum();
    (slope, (rss / (n - 2.0) / sxx).sqrt())
}

/// Runs `step` (one step, then whether the loop is done) until it reports done, at most
/// `budget` times; panics, naming `what`, if the budget runs out, so that a loop whose end
/// condition is never met (a wrong sign) fails instead of running forever. Returns the steps
/// taken.
pub fn until(budget: u64, what: &str, mut step: impl FnMut() -> bool) -> u64 {
    for k in 1..=budget {
        if step() {
            return k;
        }
    }
    panic!("{what}: not done within {budget} steps");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_line_is_exact_and_its_error_zero() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y: Vec<f64> = x.iter().map(|a| 2.0 - 0.5 * a).collect();
        let (b, se) = slope_se(&x, &y);
        assert!((b + 0.5).abs() < 1e-15 && se < 1e-15);
        // y = (2, 1.5, 2, 0.5): slope −0.4, residuals (−0.1, −0.2, 0.7, −0.4), Σr² = 0.7,
        // Σ(x − x̄)² = 5, so SE = √(0.7/2/5)
        let (b, se) = slope_se(&x, &[2.0, 1.5, 2.0, 0.5]);
        assert!((b + 0.4).abs() < 1e-15, "{b}");
        assert!((se - (0.7f64 / 2.0 / 5.0).sqrt()).abs() < 1e-15, "{se}");
    }

    #[test]
    fn a_loop_past_its_budget_fails() {
        assert_eq!(until(5, "x", || true), 1);
        assert!(std::panic::catch_unwind(|| until(5, "never", || false)).is_err());
    }
}
