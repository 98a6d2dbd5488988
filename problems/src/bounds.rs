//! The documented bounds on every size and count handforce reads from a file or the command
//! line, checked before anything is allocated or run, so that work and memory stay bounded
//! whatever the input (a 200 KB file cannot ask for 80 GB, `--duration 1e300` cannot run
//! without end). A value outside its range is an error naming the field and the range.
//!
//! | what | range |
//! |---|---|
//! | fbar length N (`particular`) | 0 ..= [`MAX_COMPONENTS`] |
//! | free parameters e (columns of E) | 0 ..= [`MAX_FREE`], and N e <= [`MAX_BASIS_ENTRIES`] |
//! | force indices of one contact | 1 ..= 3, distinct |
//! | moment indices of one contact | 0 ..= 3, distinct, none a force index |
//! | control rate (`rate_hz`, `--rate`) | (0, [`MAX_RATE_HZ`]] Hz |
//! | simulated time (`duration`, `--duration`) | (0, [`MAX_DURATION_S`]] s |
//! | control ticks (duration x rate) | 1 ..= [`MAX_TICKS`] |
//! | integration substeps per tick | 1 ..= [`MAX_SUBSTEPS`] |
//! | integration steps in all (ticks x substeps) | <= [`MAX_STEPS`] |
//! | repeats (`--repeat`) | 1 ..= [`MAX_REPEAT`] |
//! | worker threads (`--threads`) | 1 ..= [`MAX_THREADS`] |
//! | input file size | <= [`crate::io::MAX_INPUT_BYTES`] |

use crate::error::ProblemError;

/// Largest fbar (contact components plus tendons): a hand of hundreds of fingers.
pub const MAX_COMPONENTS: usize = 100_000;
/// Largest number of free parameters e.
pub const MAX_FREE: usize = 2_000;
/// Largest internal basis, N x e entries (80 MB of doubles).
pub const MAX_BASIS_ENTRIES: usize = 10_000_000;
/// Largest force (and moment) index count of one contact: a wrench has three of each.
pub const MAX_CONTACT_COMPONENTS: usize = 3;
/// Fastest control rate, Hz.
pub const MAX_RATE_HZ: f64 = 100_000.0;
/// Longest simulated time, s.
pub const MAX_DURATION_S: f64 = 3_600.0;
/// Most control ticks of one run.
pub const MAX_TICKS: usize = 1_000_000;
/// Most integration substeps per tick.
pub const MAX_SUBSTEPS: usize = 1_000;
/// Most integration steps of one run.
pub const MAX_STEPS: usize = 20_000_000;
/// Most repeats per (solver, instance).
pub const MAX_REPEAT: usize = 1_000;
/// Most worker threads.
pub const MAX_THREADS: usize = 256;

/// `value` in `1..=max`, or an error naming `field` and the range.
pub fn count(field: &str, value: usize, max: usize) -> Result<(), ProblemError> {
    if (1..=max).contains(&value) {
        Ok(())
    } else {
        Err(ProblemError::invalid(field, format!("must be in 1..={max}, found {value}")))
    }
}

/// `value` finite in `(0, max]`, or an error naming `field` and the range.
pub fn positive_up_to(field: &str, value: f64, max: f64) -> Result<(), ProblemError> {
    if value > 0.0 && value <= max {
        Ok(())
    } else {
        Err(ProblemError::invalid(
            field,
            format!("must be in (0, {max}], found {}", crate::number::fmt_num(value, None)),
        ))
    }
}
