//! Property-test plumbing: named, bounded strategies run by a runner with a replayable seed.
//!
//! Every property test draws its cases from a ChaCha generator seeded by
//! `DIMDEM_PROPTEST_SEED` (default 20170319, the paper's acceptance date), so a failure is
//! replayed by running the same test again; `PROPTEST_CASES` raises the case count for
//! longer runs (default per test, a few seconds each).

use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// The seed in use.
pub fn seed() -> u64 {
    std::env::var("DIMDEM_PROPTEST_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(20_170_319)
}

/// A runner with `default_cases` cases (or `PROPTEST_CASES`) and the replayable seed.
pub fn runner(default_cases: u32) -> TestRunner {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(default_cases);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed().to_le_bytes());
    let config = Config { cases, failure_persistence: None, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes))
}
