//! Seeded mutation testing for the readers of outside data: valid fixtures are
//! damaged (byte flips, truncations, deletions, duplications, number swaps)
//! and each damaged input must give a result or an error that names it, never
//! a panic.

use icmpg::rng::Rng;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

/// Numbers that readers get wrong: signs, zero, overflow, subnormals, non-finite.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1",
    "2",
    "7",
    "65535",
    "65536",
    "2147483647",
    "4294967296",
    "18446744073709551616",
    "99999999999999999999999",
    "1e38",
    "-3.5e38",
    "1e309",
    "1e-45",
    "0.0000001",
    "NaN",
    "inf",
    "-inf",
];

/// How many inputs each reader is given, at most, and for how long.
pub const INPUTS: usize = 10_000;
pub const BUDGET: Duration = Duration::from_secs(18);

/// `input` with one to three mutations applied.
pub fn mutate(rng: &mut Rng, input: &[u8]) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..1 + rng.below(3) {
        if out.is_empty() {
            break;
        }
        let at = rng.below(out.len());
        let span = 1 + rng.below(out.len().min(64));
        let end = (at + span).min(out.len());
        match rng.below(5) {
            0 => out[at] ^= 1 << rng.below(8),
            1 => out.truncate(at),
            2 => {
                out.drain(at..end);
            }
            3 => {
                let copy = out[at..end].to_vec();
                let to = rng.below(out.len() + 1);
                out.splice(to..to, copy);
            }
            _ => swap_number(rng, &mut out, at),
        }
    }
    out
}

/// Replaces the run of digits at or after `at` with one of [`NUMBERS`].
fn swap_number(rng: &mut Rng, bytes: &mut Vec<u8>, at: usize) {
    let Some(start) = (at..bytes.len()).find(|&i| bytes[i].is_ascii_digit()) else {
        return;
    };
    let end = (start..bytes.len())
        .find(|&i| !(bytes[i].is_ascii_digit() || bytes[i] == b'.'))
        .unwrap_or(bytes.len());
    let number = NUMBERS[rng.below(NUMBERS.len())].as_bytes();
    bytes.splice(start..end, number.iter().copied());
}

/// What a run found.
#[derive(Debug, Default)]
pub struct Outcome {
    pub ran: usize,
    pub accepted: usize,
    pub refused: usize,
}

/// Gives `read` up to [`INPUTS`] mutations of `fixtures` within [`BUDGET`],
/// from `seed`. `read` returns `Ok(())` when the input was read, or the error
/// message, which must pass `names_input`. Fails on the first panic or
/// unnamed error, with the seed and input number to replay it.
pub fn run(
    what: &str,
    seed: u64,
    fixtures: &[Vec<u8>],
    mut read: impl FnMut(usize, &[u8]) -> Result<(), String>,
    names_input: impl Fn(usize, &str) -> bool,
) -> Outcome {
    for (i, fixture) in fixtures.iter().enumerate() {
        if let Err(e) = read(i, fixture) {
            panic!("{what}: fixture {i} does not read before any mutation: {e}");
        }
    }
    let mut rng = Rng::new(seed);
    let mut outcome = Outcome::default();
    let started = Instant::now();
    while outcome.ran < INPUTS && started.elapsed() < BUDGET {
        let n = outcome.ran;
        let input = mutate(&mut rng, &fixtures[n % fixtures.len()]);
        let result = catch_unwind(AssertUnwindSafe(|| read(n, &input)));
        let keep = || {
            let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("mutations");
            let _ = std::fs::create_dir_all(&dir);
            let file = dir.join(format!("{what}-{seed}-{n}.bin"));
            let _ = std::fs::write(&file, &input);
            file
        };
        match result {
            Ok(Ok(())) => outcome.accepted += 1,
            Ok(Err(message)) if names_input(n, &message) => outcome.refused += 1,
            Ok(Err(message)) => panic!(
                "{what}: input {n} (seed {seed}, kept at {}) gave an error that does not name it: {message}",
                keep().display()
            ),
            Err(_) => panic!(
                "{what}: input {n} (seed {seed}, kept at {}) panicked the reader",
                keep().display()
            ),
        }
        outcome.ran += 1;
    }
    println!(
        "{what}: {} mutated inputs in {:.1} s: {} read, {} refused with a named error",
        outcome.ran,
        started.elapsed().as_secs_f32(),
        outcome.accepted,
        outcome.refused
    );
    assert!(outcome.refused > 0, "{what}: no mutation was refused");
    outcome
}
