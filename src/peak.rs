//! The core's peak rate, measured in the same run as the solves it is compared with: the
//! Hessian kernel of the Newton solvers ([`syrk_lower`]) on a 64 x 64 matrix, large enough
//! to keep the arithmetic units busy and small enough to stay in the L1 cache. The Newton
//! rows of `bench --json` state their achieved GFLOP/s against it.

use std::sync::OnceLock;
use std::time::Instant;

use handforce_problems::problem::kernels::syrk_lower;
use nalgebra::DMatrix;

/// Side of the square matrix of the peak measurement.
pub const PEAK_SIZE: usize = 64;

/// GFLOP/s of [`syrk_lower`] on a [`PEAK_SIZE`]-square matrix (`n e (e + 1)` flops a
/// call): the fastest of 21 batches of calls, each batch about a millisecond (machine noise
/// only slows a batch down, and a median taken in a slow spell of a shared machine put the
/// peak below the solves measured later). Measured once per process and then returned from
/// memory.
pub fn peak_gflops() -> f64 {
    static PEAK: OnceLock<f64> = OnceLock::new();
    *PEAK.get_or_init(measure)
}

fn measure() -> f64 {
    let n = PEAK_SIZE;
    // row-major, n rows of stride n (a multiple of 4)
    let b: Vec<f64> = (0..n * n).map(|k| ((k / n * 13 + k % n * 7) % 17) as f64 / 17.0 - 0.45).collect();
    let mut h = DMatrix::zeros(n, n);
    let flops = (n * n * (n + 1)) as f64;
    // calls per batch: about 1 ms at a few GFLOP/s
    let calls = 20;
    syrk_lower(&b, n, &mut h);
    let rates: Vec<f64> = (0..21)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..calls {
                syrk_lower(std::hint::black_box(&b), n, &mut h);
            }
            std::hint::black_box(&h);
            flops * calls as f64 / t.elapsed().as_secs_f64().max(1e-9) * 1e-9
        })
        .collect();
    rates.into_iter().fold(0.0, f64::max)
}
