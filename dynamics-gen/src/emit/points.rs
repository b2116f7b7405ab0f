//! Emission of the drawing: an inherent `points` method with a fixed-size array of
//! `dynamics_api::Point`, a `static <TYPE>_DRAWING: Drawing`, and the two `System` methods
//! that expose them.

use super::{ident, signature, to_upper_snake, Emitter, Scope};
use crate::drawing::PointKind;
use crate::expr::Id;
use crate::hash::{FastMap, FastSet};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

/// What the drawing adds to the generated file (all empty without a drawing).
#[derive(Default)]
pub(super) struct Items {
    /// Inherent methods.
    pub methods: Vec<TokenStream>,
    /// Items at module level.
    pub statics: TokenStream,
    /// Methods of the `System` impl.
    pub trait_items: TokenStream,
    /// The block of `points`, for its tape.
    pub block: Option<super::BlockTokens>,
}

pub(super) fn emit(em: &mut Emitter, n: &Literal) -> Items {
    let Some(d) = em.model.drawing.clone() else {
        return Items::default();
    };
    let zero = em.g.int(0);
    let raw: Vec<Id> = d
        .points
        .iter()
        .flat_map(|p| (0..3).map(|k| p.pos.get(k).copied().unwrap_or(zero)))
        .collect();
    let roots: Vec<Id> = raw
        .iter()
        .map(|&id| em.lowering.lower(&mut em.g, id))
        .collect();
    let labels: Vec<String> = (0..d.points.len())
        .flat_map(|i| ["x", "y", "z"].map(|c| format!("p{i}_{c}")))
        .collect();
    let (inputs, used) = em.bind_inputs(&roots);
    let mut named = FastMap::default();
    let mut taken = FastSet::default();
    let blk = em.block(&roots, &labels, &mut named, &mut taken, Scope::Method);
    let block = Some(super::BlockTokens::from(&blk));
    let stmts = blk.stmts;
    let pts: Vec<TokenStream> = blk
        .exprs
        .chunks(3)
        .map(|c| {
            let (x, y, z) = (&c[0], &c[1], &c[2]);
            quote!(dynamics_api::Point::new(#x, #y, #z))
        })
        .collect();
    let np = Literal::usize_unsuffixed(d.points.len());
    let args = signature(used, false, n);
    let names: Vec<&str> = d.points.iter().map(|p| p.name.as_str()).collect();
    let doc = format!(
        " Positions of the drawing's points ({}) at `q`, in the world frame (m){}.",
        names.join(", "),
        if d.dim == 2 { ", z = 0" } else { "" }
    );
    let method = quote! {
        #[doc = #doc]
        pub fn points(&self, #args) -> [dynamics_api::Point; #np] {
            #(#inputs)*
            #(#stmts)*
            [#(#pts),*]
        }
    };
    let kinds: Vec<TokenStream> = d
        .points
        .iter()
        .map(|p| match p.kind {
            PointKind::Base => quote!(PointKind::Base),
            PointKind::Joint => quote!(PointKind::Joint),
            PointKind::Mass => quote!(PointKind::Mass),
            PointKind::Marker => quote!(PointKind::Marker),
        })
        .collect();
    let segs: Vec<TokenStream> = d
        .segments
        .iter()
        .map(|[a, b]| {
            let (a, b) = (Literal::usize_unsuffixed(*a), Literal::usize_unsuffixed(*b));
            quote!([#a, #b])
        })
        .collect();
    let joints: Vec<TokenStream> = d
        .joints
        .iter()
        .map(|j| match j {
            Some(i) => {
                let i = Literal::usize_unsuffixed(*i);
                quote!(Some(#i))
            }
            None => quote!(None),
        })
        .collect();
    let dim = Literal::usize_unsuffixed(d.dim);
    let up: Vec<TokenStream> = d.up.iter().map(|x| super::float(*x)).collect();
    let origin = &d.origin;
    let ty = ident(&em.model.type_name);
    let static_name = format_ident!("{}_DRAWING", to_upper_snake(&em.model.type_name));
    let static_doc = format!(" How to draw [`{}`].", em.model.type_name);
    let statics = quote! {
        #[doc = #static_doc]
        pub static #static_name: dynamics_api::Drawing = dynamics_api::Drawing {
            dim: #dim,
            points: &[#(dynamics_api::PointInfo { name: #names, kind: dynamics_api::#kinds }),*],
            segments: &[#(#segs),*],
            joints: &[#(#joints),*],
            up: [#(#up),*],
            origin: #origin,
        };
    };
    let trait_items = quote! {
        fn drawing(&self) -> Option<&'static dynamics_api::Drawing> {
            Some(&#static_name)
        }

        fn points_into(&self, q1: &Vector<#n>, q2: f64, out: &mut [dynamics_api::Point]) -> usize {
            let p = #ty::points(self, q1, q2);
            for (o, x) in out.iter_mut().zip(p.iter()) {
                *o = *x;
            }
            p.len()
        }
    };
    Items {
        methods: vec![method],
        statics,
        trait_items,
        block,
    }
}
