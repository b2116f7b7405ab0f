//! The partitioned model's `S = M11 - M12 M12^T / M22`, `B = S^-1` and `A = B r`,
//! `r = M12 h2 / M22 - h1` (eqs. (10)-(11)), as expressions.

use crate::expr::{Graph, Id};
use crate::num::Num;

/// `S`, `r`, `B` and `A`.
type Partitioned = (Vec<Vec<Id>>, Vec<Id>, Vec<Vec<Id>>, Vec<Id>);

/// `S`, `r`, `B` and `A` from `M` and `h`; with `one_division`, `B` and `A` of one or two active
/// coordinates take one division ([`b_and_a_one_division`]), else `B` is [`inverse`] of `S`.
pub(super) fn schur_b_a(g: &mut Graph, m: &[Vec<Id>], h: &[Id], one_division: bool) -> Partitioned {
    let na = m.len() - 1;
    let m22 = m[na][na];
    let inv_m22 = g.pow(m22, Num::MINUS_ONE);
    let s: Vec<Vec<Id>> = (0..na)
        .map(|i| {
            (0..na)
                .map(|j| {
                    let p = g.product(&[
                        (m[i][na], Num::ONE),
                        (m[j][na], Num::ONE),
                        (inv_m22, Num::ONE),
                    ]);
                    g.sub(m[i][j], p)
                })
                .collect()
        })
        .collect();
    let r: Vec<Id> = (0..na)
        .map(|i| {
            let p = g.product(&[(m[i][na], Num::ONE), (h[na], Num::ONE), (inv_m22, Num::ONE)]);
            g.sub(p, h[i])
        })
        .collect();
    let (b, a) = if na <= 2 && one_division {
        b_and_a_one_division(g, m, h)
    } else {
        let b = inverse(g, &s);
        let a = (0..na)
            .map(|i| {
                let items: Vec<Id> = (0..na).map(|j| g.mul(b[i][j], r[j])).collect();
                g.sum(&items)
            })
            .collect();
        (b, a)
    };
    (s, r, b, a)
}

/// `B` and `A` for one or two active coordinates with one division: with
/// `T = M22 S = M22 M11 - M12 M12'` and `R = M22 r = M12 h2 - M22 h1` (no division),
/// `B = S^-1 = M22 adj(T) / det(T)` and `A = B r = adj(T) R / det(T)`. The generated code
/// computes `1 / det(T)` once; the textbook order (`1 / M22`, then `1 / det(S)`) takes two
/// divisions one after the other.
fn b_and_a_one_division(g: &mut Graph, m: &[Vec<Id>], h: &[Id]) -> (Vec<Vec<Id>>, Vec<Id>) {
    let na = m.len() - 1;
    let m22 = m[na][na];
    let t: Vec<Vec<Id>> = (0..na)
        .map(|i| {
            (0..na)
                .map(|j| {
                    let a = g.mul(m22, m[i][j]);
                    let b = g.mul(m[i][na], m[j][na]);
                    g.sub(a, b)
                })
                .collect()
        })
        .collect();
    let big_r: Vec<Id> = (0..na)
        .map(|i| {
            let a = g.mul(m[i][na], h[na]);
            let b = g.mul(m22, h[i]);
            g.sub(a, b)
        })
        .collect();
    let (adj, det) = if na == 1 {
        (vec![vec![g.int(1)]], t[0][0])
    } else {
        let ad = g.mul(t[0][0], t[1][1]);
        let bc = g.mul(t[0][1], t[1][0]);
        let minus = |g: &mut Graph, x: Id| g.scale(x, Num::MINUS_ONE);
        let adj = vec![
            vec![t[1][1], minus(g, t[0][1])],
            vec![minus(g, t[1][0]), t[0][0]],
        ];
        (adj, g.sub(ad, bc))
    };
    let inv = g.pow(det, Num::MINUS_ONE);
    let b = (0..na)
        .map(|i| {
            (0..na)
                .map(|j| g.product(&[(m22, Num::ONE), (adj[i][j], Num::ONE), (inv, Num::ONE)]))
                .collect()
        })
        .collect();
    let a = (0..na)
        .map(|i| {
            let items: Vec<Id> = (0..na).map(|j| g.mul(adj[i][j], big_r[j])).collect();
            let sum = g.sum(&items);
            g.mul(sum, inv)
        })
        .collect();
    (b, a)
}

/// `S^-1` as expressions: the adjugate formula for sizes 1 and 2, and beyond that a
/// fixed-size Cholesky factorization `S = L L'` written out entry by entry, with
/// `S^-1 = W' W`, `W = L^-1`. A pivot that is not positive gives NaN (the square root of a
/// negative number), never a wrong finite value.
fn inverse(g: &mut Graph, s: &[Vec<Id>]) -> Vec<Vec<Id>> {
    let n = s.len();
    match n {
        1 => vec![vec![g.pow(s[0][0], Num::MINUS_ONE)]],
        2 => {
            let ad = g.mul(s[0][0], s[1][1]);
            let bc = g.mul(s[0][1], s[1][0]);
            let det = g.sub(ad, bc);
            let inv = g.pow(det, Num::MINUS_ONE);
            let e = |g: &mut Graph, x: Id, k: Num| {
                let p = g.mul(x, inv);
                g.scale(p, k)
            };
            vec![
                vec![e(g, s[1][1], Num::ONE), e(g, s[0][1], Num::MINUS_ONE)],
                vec![e(g, s[1][0], Num::MINUS_ONE), e(g, s[0][0], Num::ONE)],
            ]
        }
        _ => {
            // L (lower triangular) and the reciprocals of its diagonal.
            let zero = g.int(0);
            let mut l = vec![vec![zero; n]; n];
            let mut inv_diag = vec![zero; n];
            for j in 0..n {
                let mut items = vec![(s[j][j], Num::ONE)];
                for k in 0..j {
                    items.push((g.pow(l[j][k], Num::int(2)), Num::MINUS_ONE));
                }
                let pivot = g.linear(&items);
                l[j][j] = g.pow(pivot, Num::rat(1, 2));
                inv_diag[j] = g.pow(pivot, Num::rat(-1, 2));
                for i in j + 1..n {
                    let mut items = vec![(s[i][j], Num::ONE)];
                    for k in 0..j {
                        items.push((g.mul(l[i][k], l[j][k]), Num::MINUS_ONE));
                    }
                    let num = g.linear(&items);
                    l[i][j] = g.mul(num, inv_diag[j]);
                }
            }
            // W = L^-1, lower triangular: w_ii = 1/l_ii, w_ij = -(sum_{k=j}^{i-1} l_ik w_kj) / l_ii.
            let mut w = vec![vec![zero; n]; n];
            for i in 0..n {
                w[i][i] = inv_diag[i];
                for j in 0..i {
                    let items: Vec<Id> = (j..i).map(|k| g.mul(l[i][k], w[k][j])).collect();
                    let sum = g.sum(&items);
                    let p = g.mul(sum, inv_diag[i]);
                    w[i][j] = g.neg(p);
                }
            }
            let mut b = vec![vec![zero; n]; n];
            for i in 0..n {
                for j in i..n {
                    let items: Vec<Id> = (j..n).map(|k| g.mul(w[k][i], w[k][j])).collect();
                    b[i][j] = g.sum(&items);
                    b[j][i] = b[i][j];
                }
            }
            b
        }
    }
}
