//! Token helpers of the emitter: literals, identifiers, operator precedence, grouped chains,
//! the names of a method's outputs and its argument list.

use crate::num::Num;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// Precedence of an emitted expression, lowest first.
#[derive(Clone, Copy, PartialEq, PartialOrd)]
pub(super) enum Prec {
    Sum,
    Neg,
    Product,
    Atom,
}

/// An identifier token for a name already made safe ([`sanitize`]).
pub(super) fn ident(name: &str) -> proc_macro2::Ident {
    format_ident!("{}", name)
}

/// A float literal that reads back as exactly `v` (shortest round-trip form).
pub(super) fn float(v: f64) -> TokenStream {
    // The model rejects non-finite constants (`check`); this keeps the emitter total.
    if v.is_nan() {
        return quote!(f64::NAN);
    }
    if v.is_infinite() {
        return if v > 0.0 {
            quote!(f64::INFINITY)
        } else {
            quote!(f64::NEG_INFINITY)
        };
    }
    let text = format!("{v:?}");
    let lit = syn::LitFloat::new(&text, proc_macro2::Span::call_site());
    quote!(#lit)
}

/// Most operands of one `+` or `*` chain written flat; longer chains are grouped in
/// parentheses, so that no emitted expression is a left-deep chain of thousands of nodes.
pub(super) const MAX_FLAT: usize = 64;

/// `t1 ± t2 ± ...` from `(negated, term)` pairs, grouped in parentheses by [`MAX_FLAT`].
pub(super) fn grouped_sum(mut level: Vec<(bool, TokenStream)>) -> TokenStream {
    let flat = |terms: &[(bool, TokenStream)]| {
        let mut out = TokenStream::new();
        for (i, (neg, body)) in terms.iter().enumerate() {
            match (i, neg) {
                (0, false) => out.extend(body.clone()),
                (0, true) => out.extend(quote!(-#body)),
                (_, false) => out.extend(quote!(+ #body)),
                (_, true) => out.extend(quote!(- #body)),
            }
        }
        out
    };
    while level.len() > MAX_FLAT {
        level = level
            .chunks(MAX_FLAT)
            .map(|c| {
                let g = flat(c);
                (false, quote!((#g)))
            })
            .collect();
    }
    flat(&level)
}

/// `f1 * f2 * ...`, grouped in parentheses by [`MAX_FLAT`].
pub(super) fn grouped_product(mut level: Vec<TokenStream>) -> TokenStream {
    let flat = |fs: &[TokenStream]| match fs.split_first() {
        None => quote!(1.0),
        Some((first, rest)) => rest.iter().fold(first.clone(), |acc, f| quote!(#acc * #f)),
    };
    while level.len() > MAX_FLAT {
        level = level
            .chunks(MAX_FLAT)
            .map(|c| {
                let g = flat(c);
                quote!((#g))
            })
            .collect();
    }
    flat(&level)
}

/// A rational constant as a float literal, with its precedence (negative: prefix minus).
pub(super) fn num_tokens(n: Num) -> (TokenStream, Prec) {
    let v = n.to_f64();
    if v < 0.0 {
        let t = float(-v);
        (quote!(-#t), Prec::Neg)
    } else {
        (float(v), Prec::Atom)
    }
}

/// `t`, in parentheses when its precedence is below `min`.
pub(super) fn wrap((t, p): (TokenStream, Prec), min: Prec) -> TokenStream {
    if p < min {
        quote!((#t))
    } else {
        t
    }
}

/// A name that is a Rust keyword gets a trailing underscore.
pub(super) fn sanitize(name: &str) -> String {
    const KEYWORDS: &[&str] = &[
        "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn",
        "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref",
        "return", "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe",
        "use", "where", "while", "async", "await", "dyn", "abstract", "become", "box", "do",
        "final", "macro", "override", "priv", "typeof", "unsized", "virtual", "yield", "try",
        "gen",
    ];
    if KEYWORDS.contains(&name) {
        format!("{name}_")
    } else {
        name.to_string()
    }
}

/// `name: value` in a struct literal, or the shorthand `name` when the value is that name.
pub(super) fn field(name: &str, value: &TokenStream) -> TokenStream {
    let n = ident(name);
    if value.to_string() == name {
        quote!(#n)
    } else {
        quote!(#n: #value)
    }
}

/// `CamelCase` to `CAMEL_CASE`.
pub(super) fn to_upper_snake(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            out.push('_');
        }
        out.extend(c.to_uppercase());
    }
    out
}

/// What a method returns.
#[derive(Clone, Copy)]
pub(super) enum Shape {
    Matrix,
    Vector,
    Scalar,
}

/// Names for the outputs of a method: `m11_0_1` for matrices, `h1_0` for vectors, the
/// method's name for a scalar.
pub(super) fn labels_for(name: &str, shape: Shape, n: usize) -> Vec<String> {
    match shape {
        Shape::Matrix => (0..n)
            .flat_map(|i| (0..n).map(move |j| format!("{name}_{i}_{j}")))
            .collect(),
        Shape::Vector => (0..n).map(|i| format!("{name}_{i}")).collect(),
        Shape::Scalar => vec![name.to_string()],
    }
}

/// The argument list of a method; unused inputs get a leading underscore.
pub(super) fn signature(
    used: [bool; 4],
    velocities: bool,
    n: &proc_macro2::Literal,
) -> TokenStream {
    let name = |i: usize, s: &str| {
        if used[i] {
            ident(s)
        } else {
            format_ident!("_{}", s)
        }
    };
    let (q1, q2) = (name(0, "q1"), name(1, "q2"));
    if velocities {
        let (q1d, q2d) = (name(2, "q1dot"), name(3, "q2dot"));
        quote!(#q1: &Vector<#n>, #q2: f64, #q1d: &Vector<#n>, #q2d: f64)
    } else {
        quote!(#q1: &Vector<#n>, #q2: f64)
    }
}
