//! `cargo bench --bench kernels`: the dense kernels of one Newton iteration, at the sizes of
//! the built-in sets (e = 6, 7, 15, 64) and between (20, 30): handforce's in-place
//! Cholesky (`newton::linalg`) against faer's in-place `llt` over a reused `MemBuffer` and
//! nalgebra's allocating `cholesky`. Each iteration factors a copy of the same SPD matrix
//! and solves one right-hand side.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch, LltRegularization};
use faer::linalg::cholesky::llt::solve::{solve_in_place_scratch, solve_in_place_with_conj};
use faer::{Conj, MatMut, MatRef, Par, Spec};
use handforce_solvers::newton::linalg;
use nalgebra::{DMatrix, DVector};

fn spd(n: usize) -> DMatrix<f64> {
    let b = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.4);
    &b * b.transpose() + DMatrix::identity(n, n) * 0.1
}

fn bench_cholesky(c: &mut Criterion) {
    let mut group = c.benchmark_group("cholesky+solve");
    for n in [6usize, 7, 15, 20, 30, 64] {
        let a = spd(n);
        let rhs = DVector::from_fn(n, |i, _| i as f64 - 2.5);
        let mut l = a.clone();
        let mut x = rhs.clone();
        let mut inv = vec![0.0; n];
        group.bench_with_input(BenchmarkId::new("handforce", n), &n, |bch, _| {
            bch.iter(|| {
                l.copy_from(&a);
                assert!(linalg::cholesky_in_place(&mut l, &mut inv));
                x.copy_from(&rhs);
                linalg::cholesky_solve_in_place(&l, &inv, &mut x);
                black_box(x[0])
            })
        });
        let req = cholesky_in_place_scratch::<f64>(n, Par::Seq, Spec::default()).or(solve_in_place_scratch::<f64>(
            n,
            1,
            Par::Seq,
        ));
        let mut mem = MemBuffer::new(req);
        group.bench_with_input(BenchmarkId::new("faer", n), &n, |bch, _| {
            bch.iter(|| {
                l.copy_from(&a);
                let stack = MemStack::new(&mut mem);
                let lm = MatMut::from_column_major_slice_mut(l.as_mut_slice(), n, n);
                cholesky_in_place(lm, LltRegularization::default(), Par::Seq, stack, Spec::default()).unwrap();
                x.copy_from(&rhs);
                let lr = MatRef::from_column_major_slice(l.as_slice(), n, n);
                let xm = MatMut::from_column_major_slice_mut(x.as_mut_slice(), n, 1);
                solve_in_place_with_conj(lr, Conj::No, xm, Par::Seq, MemStack::new(&mut mem));
                black_box(x[0])
            })
        });
        group.bench_with_input(BenchmarkId::new("nalgebra", n), &n, |bch, _| {
            bch.iter(|| black_box(a.clone().cholesky().unwrap().solve(&rhs)[0]))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_cholesky);
criterion_main!(benches);
