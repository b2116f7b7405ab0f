//! SIMD lanes in the generated code: the angles of one block in one `trig::sin_cos_n` call,
//! and `terms_x4`, the straight-line code of `terms` over four states in the lanes of
//! `dynamics_api::lanes::X4` (every lane equal to `terms` of its state bit for bit).

use super::{ident, Emitter, Scope, Trig};
use crate::desc::Func;
use crate::expr::{Id, Node};
use crate::hash::{FastMap, FastSet};
use crate::num::Num;
use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

impl Emitter<'_> {
    /// Binds `sin` and `cos` of every angle of `bound` that is an input (two or more of
    /// them) with one `trig::sin_cos_n` call at the top of the block, and marks them in
    /// `paired` (a `sin` or `cos` the block does not use is computed and dropped: the lanes
    /// compute both anyway).
    pub(super) fn group_angles(
        &self,
        bound: &[Id],
        named: &mut FastMap<Id, TokenStream>,
        taken: &mut FastSet<String>,
        scope: Scope,
        stmts: &mut Vec<TokenStream>,
        paired: &mut FastSet<Id>,
    ) {
        if self.trig != Trig::Inline || self.x4.get() {
            return;
        }
        let g = &self.g;
        let mut angles: Vec<Id> = Vec::new();
        for &id in bound {
            if let Node::Call(Func::Sin | Func::Cos, a) = *g.node(id) {
                let ready = named.contains_key(&a) || matches!(g.node(a), Node::Sym(_));
                if ready && !angles.contains(&a) {
                    angles.push(a);
                }
            }
        }
        if angles.len() < 2 {
            return;
        }
        let bound_set: FastSet<Id> = bound.iter().copied().collect();
        let (mut sins, mut coss, mut args) = (Vec::new(), Vec::new(), Vec::new());
        for &a in &angles {
            let base = self.angle_label(a);
            args.push(self.render(a, named, scope).0);
            for (f, prefix) in [(Func::Sin, "s"), (Func::Cos, "c")] {
                let out = if f == Func::Sin { &mut sins } else { &mut coss };
                match g
                    .node_id(&Node::Call(f, a))
                    .filter(|t| bound_set.contains(t))
                {
                    Some(t) => {
                        let n = ident(&self.fresh(taken, &format!("{prefix}_{base}")));
                        named.insert(t, quote!(#n));
                        paired.insert(t);
                        out.push(quote!(#n));
                    }
                    None => out.push(quote!(_)),
                }
            }
        }
        self.trig_used.set(true);
        stmts.push(quote!(let ([#(#sins),*], [#(#coss),*]) = trig::sin_cos_n([#(#args),*]);));
    }
}

/// `f(arg)` over lanes: `sin` and `cos` by `X4`'s own (as `dynamics_api::trig`), every other
/// function by the scalar one lane by lane.
pub(super) fn call_x4(f: Func, arg: TokenStream) -> TokenStream {
    let m = ident(f.name());
    match f {
        Func::Sin | Func::Cos => quote!(dynamics_api::lanes::x4(#arg).#m()),
        _ => quote!(dynamics_api::lanes::x4(#arg).map(f64::#m)),
    }
}

/// `base^e` over lanes, lane by lane with the scalar `powi`, `sqrt` or `powf` (the exponents
/// 1 and the square of a name are plain arithmetic and stay with the caller).
pub(super) fn power_x4(base: TokenStream, e: Num) -> TokenStream {
    let x = quote!(dynamics_api::lanes::x4(#base));
    match e.as_int() {
        Some(n) if i32::try_from(n).is_ok() => {
            let n = proc_macro2::Literal::i32_unsuffixed(n as i32);
            quote!(#x.map(|v| dynamics_api::math::powi(v, #n)))
        }
        _ if e == Num::rat(1, 2) => quote!(#x.map(dynamics_api::math::sqrt)),
        _ => {
            let v = super::float(e.to_f64());
            quote!(#x.map(|v| dynamics_api::math::powf(v, #v)))
        }
    }
}

/// `let name = lanes of the four states' input`: entry `i` of a vector input, or a scalar one.
pub(super) fn bind_x4(name: &Ident, src: &Ident, entry: Option<usize>) -> TokenStream {
    match entry {
        Some(i) => {
            let i = proc_macro2::Literal::usize_unsuffixed(i);
            quote!(let #name = dynamics_api::lanes::X4::new([#src[0][#i], #src[1][#i], #src[2][#i], #src[3][#i]]);)
        }
        None => quote!(let #name = dynamics_api::lanes::X4::new(*#src);),
    }
}

/// The inherent `terms_x4` and the trait's method that calls it, from the roots and labels
/// of `terms` (in its order: `m11`, `m12`, `m22`, `h1`, `h2`, potential, energy, `b`, `a`).
pub(super) fn terms_x4(
    em: &Emitter,
    roots: &[Id],
    labels: &[String],
    na: usize,
) -> (TokenStream, TokenStream) {
    em.x4.set(true);
    let mut named = FastMap::default();
    let mut taken = FastSet::default();
    let (inputs, used) = em.bind_inputs(roots);
    let blk = em.block(roots, labels, &mut named, &mut taken, Scope::Method);
    em.x4.set(false);
    let outs: Vec<Ident> = (0..blk.exprs.len())
        .map(|k| ident(&em.fresh(&mut taken, &format!("lanes_{k}"))))
        .collect();
    let binds = outs
        .iter()
        .zip(&blk.exprs)
        .map(|(o, e)| quote!(let #o = dynamics_api::lanes::x4(#e).to_array();));
    let n = proc_macro2::Literal::usize_unsuffixed(na);
    // Four struct literals, not `array::from_fn` over a closure: the compiler then neither
    // calls the closure per lane nor copies each `Terms` through memcpy.
    let lane_terms: Vec<TokenStream> = (0..4)
        .map(|l| {
            let l = proc_macro2::Literal::usize_unsuffixed(l);
            let mut at = 0;
            let mut take = |k: usize| {
                let v: Vec<TokenStream> = outs[at..at + k].iter().map(|o| quote!(#o[#l])).collect();
                at += k;
                v
            };
            let (m11, m12, m22, h1, h2, f, e) = (
                take(na * na),
                take(na),
                take(1),
                take(na),
                take(1),
                take(1),
                take(1),
            );
            let (b, a) = (take(na * na), take(na));
            let (m22, h2, f, e) = (&m22[0], &h2[0], &f[0], &e[0]);
            quote! {
                Terms {
                    m11: Matrix::<#n>::from_row_slice(&[#(#m11),*]),
                    b: Matrix::<#n>::from_row_slice(&[#(#b),*]),
                    a: Vector::<#n>::from_row_slice(&[#(#a),*]),
                    m12: Vector::<#n>::from_row_slice(&[#(#m12),*]),
                    m22: #m22,
                    h1: Vector::<#n>::from_row_slice(&[#(#h1),*]),
                    h2: #h2,
                    potential: #f,
                    energy: #e,
                }
            }
        })
        .collect();
    let arg = |k: usize, s: &str| {
        if used[k] {
            ident(s)
        } else {
            format_ident!("_{}", s)
        }
    };
    let (q1, q2, q1d, q2d) = (arg(0, "q1"), arg(1, "q2"), arg(2, "q1dot"), arg(3, "q2dot"));
    let stmts = blk.stmts;
    let method = quote! {
        /// [`Self::terms`] at the four states `(q1[l], q2[l], q1dot[l], q2dot[l])` at once,
        /// the same code over SIMD lanes; each result equals `terms` of its state bit for bit.
        pub fn terms_x4(
            &self,
            #q1: &[Vector<#n>; 4],
            #q2: &[f64; 4],
            #q1d: &[Vector<#n>; 4],
            #q2d: &[f64; 4],
        ) -> [Terms<#n>; 4] {
            #(#inputs)*
            #(#stmts)*
            #(#binds)*
            [#(#lane_terms),*]
        }
    };
    let ty = format_ident!("{}", em.model.type_name);
    let item = quote! {
        fn terms_x4(
            &self,
            q1: &[Vector<#n>; 4],
            q2: &[f64; 4],
            q1dot: &[Vector<#n>; 4],
            q2dot: &[f64; 4],
        ) -> [Terms<#n>; 4] {
            #ty::terms_x4(self, q1, q2, q1dot, q2dot)
        }
    };
    (method, item)
}
