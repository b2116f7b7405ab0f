//! Proc-macro front end of `dynamics-gen`: the same parser, model and emitter as the
//! build-script front end, invoked at compile time.
//!
//! ```text
//! dynamics_macros::include_system!("descriptions/rotary-pendulum.toml");
//! dynamics_macros::system!(r#"[system] ... "#);
//! ```
//! Both expand to the module contents that `build.rs` would write (the crate using them
//! depends on `dynamics-api` and `nalgebra`). A description error becomes a compile error
//! that carries the file, line, column and hint.

use proc_macro::TokenStream;
use quote::quote;
use syn::{parse_macro_input, LitStr};

fn expand(path_for_messages: &str, text: &str, tracked: Option<&str>, lit: &LitStr) -> TokenStream {
    match dynamics_gen::generate(path_for_messages, text) {
        Ok(g) => {
            let code: proc_macro2::TokenStream = match g.code.parse() {
                Ok(c) => c,
                Err(e) => {
                    return syn::Error::new(lit.span(), e.to_string())
                        .to_compile_error()
                        .into()
                }
            };
            let track = tracked.map(|p| {
                quote!(
                    const _: &str = include_str!(#p);
                )
            });
            quote!(#track #code).into()
        }
        Err(e) => syn::Error::new(lit.span(), e.to_string())
            .to_compile_error()
            .into(),
    }
}

/// Generates a system from a description file, relative to the calling crate's manifest.
#[proc_macro]
pub fn include_system(input: TokenStream) -> TokenStream {
    let lit = parse_macro_input!(input as LitStr);
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    let path = std::path::Path::new(&dir).join(lit.value());
    let shown = path.display().to_string();
    match std::fs::read_to_string(&path) {
        Ok(text) => expand(&shown, &text, Some(&shown), &lit),
        Err(e) => syn::Error::new(lit.span(), format!("cannot read {shown}: {e}"))
            .to_compile_error()
            .into(),
    }
}

/// Generates a system from a description written inline as a string literal; the system's
/// command-line name is `inline`.
#[proc_macro]
pub fn system(input: TokenStream) -> TokenStream {
    let lit = parse_macro_input!(input as LitStr);
    expand("inline.toml", &lit.value(), None, &lit)
}
