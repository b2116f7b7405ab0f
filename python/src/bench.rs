//! What `System._bench_terms` times in Rust alone: the four-state kernel, the binding's path,
//! the one-state call, in the thread's CPU time (python/bench/timing.py).

use super::*;

/// What `_bench_terms` times in Rust alone over the states, best of a number of passes.
#[derive(Clone, Copy)]
pub(crate) enum Bench {
    /// The four-state kernel `terms_x4` over the states packed four at a time before the
    /// clock starts, each result passed to `black_box` (as `casadi-race`'s `ours_x4` bench).
    Kernel,
    /// What `System.terms` runs: the states read from the row-major arrays, `terms_x4`,
    /// the results written into the nine flat output arrays (allocated before the clock).
    Binding,
    /// The one-state call `terms`, state after state, each result passed to `black_box`.
    One,
}

/// This thread's CPU time (user and system), in seconds: the clock of `_bench_terms` and of
/// `python/bench/timing.py`'s `time.thread_time`, steady under the machine's other load.
pub(crate) fn thread_cpu() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid out-pointer; the clock id is a constant the target supports.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Times `Bench` over the states `q`, `qdot` (`N + 1` values each per state): the best of
/// `repeat` passes, in seconds of this thread's CPU time.
pub(crate) struct BenchV<'a>(
    pub(crate) &'a [f64],
    pub(crate) &'a [f64],
    pub(crate) usize,
    pub(crate) Bench,
);

impl Visitor for BenchV<'_> {
    type Output = f64;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> f64 {
        use std::hint::black_box;
        let (q, qd) = (self.0, self.1);
        let w = N + 1;
        let n = q.len() / w;
        let q1 = |src: &[f64], k: usize| Vector::<N>::from_column_slice(&src[k * w..k * w + N]);
        let quads: Vec<_> = (0..n / 4)
            .map(|j| {
                let k = 4 * j;
                let a: [Vector<N>; 4] = std::array::from_fn(|l| q1(q, k + l));
                let b: [f64; 4] = std::array::from_fn(|l| q[(k + l) * w + N]);
                let c: [Vector<N>; 4] = std::array::from_fn(|l| q1(qd, k + l));
                let d: [f64; 4] = std::array::from_fn(|l| qd[(k + l) * w + N]);
                (a, b, c, d)
            })
            .collect();
        let mut bufs: Vec<Vec<f64>> = [N * N, N, 1, N, 1, N * N, N, 1, 1]
            .iter()
            .map(|w| vec![0.0; w * n])
            .collect();
        let mut best = f64::INFINITY;
        for _ in 0..self.2.max(1) {
            let t0 = thread_cpu();
            match self.3 {
                Bench::Kernel => {
                    for (a, b, c, d) in &quads {
                        black_box(s.terms_x4(a, b, c, d));
                    }
                }
                Bench::One => {
                    for k in 0..n {
                        black_box(s.terms(&q1(q, k), q[k * w + N], &q1(qd, k), qd[k * w + N]));
                    }
                }
                Bench::Binding => {
                    let [m11, m12, m22, h1, h2, b, a, f, e] = &mut bufs[..] else {
                        unreachable!()
                    };
                    TermsV {
                        q,
                        qd,
                        out: TermsOut {
                            m11,
                            m12,
                            m22,
                            h1,
                            h2,
                            b,
                            a,
                            f,
                            e,
                        },
                    }
                    .visit::<N, S>(s);
                    black_box(&bufs);
                }
            }
            best = best.min(thread_cpu() - t0);
        }
        best
    }
}
