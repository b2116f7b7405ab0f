//! Assembly of the generated file around the emitted methods.

use super::*;

/// The whole file: the parameter struct and its `Default`, the system struct and `new`, the
/// methods, the `System` implementation (defaults from `[control]` included) and the static
/// info, formatted; without `std`, no `parameters` (it returns a `Vec`).
pub(super) fn assemble(
    em: &Emitter,
    ty: &proc_macro2::Ident,
    n: &proc_macro2::Literal,
    methods: Vec<TokenStream>,
    drawing: &points::Items,
    extra_impl: &TokenStream,
    std: bool,
) -> String {
    let (drawing_static, drawing_impl) = (&drawing.statics, &drawing.trait_items);
    let model = em.model;
    let params_ty = format_ident!("{}Params", model.type_name);
    let pnames: Vec<_> = model
        .params
        .iter()
        .map(|p| ident(&sanitize(&p.name)))
        .collect();
    let pvals: Vec<_> = model.params.iter().map(|p| float(p.value)).collect();
    let parameters_fn = if std {
        quote! {
            fn parameters(&self) -> Vec<f64> {
                vec![#(self.params.#pnames),*]
            }
        }
    } else {
        TokenStream::new()
    };
    let pdocs: Vec<String> = model
        .params
        .iter()
        .map(|p| doc_text(&format!("`{}` [{}]", p.name, p.unit)))
        .collect();
    let lnames: Vec<_> = model
        .lumped
        .iter()
        .map(|l| ident(&sanitize(&l.name)))
        .collect();
    let ldocs: Vec<String> = model
        .lumped
        .iter()
        .map(|l| {
            format!(
                "Lumped parameter `{} = {}`.",
                l.name,
                model.graph.display(l.def)
            )
        })
        .collect();
    let mut taken = FastSet::default();
    let mut named = FastMap::default();
    let ldefs: Vec<TokenStream> = model
        .lumped
        .iter()
        .map(|l| em.render(l.def, &named, Scope::Constructor).0)
        .collect();
    let hoisted: Vec<Id> = em.consts.clone();
    let kdocs: Vec<String> = hoisted
        .iter()
        .enumerate()
        .map(|(i, &d)| format!(" `k[{i}] = {}`", em.g.display(d)))
        .collect();
    let kblk = em.block(&hoisted, &[], &mut named, &mut taken, Scope::Constructor);
    let ctor_roots: Vec<Id> = model
        .lumped
        .iter()
        .map(|l| l.def)
        .chain(hoisted.iter().copied())
        .collect();
    let ctor_syms: FastSet<Sym> =
        em.g.topo(&ctor_roots)
            .into_iter()
            .filter_map(|id| match em.g.node(id) {
                Node::Sym(s) => Some(*s),
                _ => None,
            })
            .collect();
    let pbinds: Vec<TokenStream> = model
        .params
        .iter()
        .filter(|p| ctor_syms.contains(&p.sym))
        .map(|p| {
            let i = ident(&sanitize(&p.name));
            quote!(let #i = params.#i;)
        })
        .collect();
    let (kstmts, kexprs) = (kblk.stmts, kblk.exprs);
    let nk = proc_macro2::Literal::usize_unsuffixed(hoisted.len());
    let doc_attr = doc_text(&model.doc);
    let doc = &model.doc;
    let source = doc_text(&format!("Source: {}.", model.source));
    let raw_source = &model.source;
    let header = format!(
        "Generated from `{}`: {} active coordinate(s), one passive revolute coordinate.",
        model.cli_name,
        model.n_active()
    );
    let cli = &model.cli_name;
    let tyname = &model.type_name;
    let active: Vec<String> = model
        .q1
        .iter()
        .map(|s| model.graph.name(*s).to_string())
        .collect();
    let passive = model.graph.name(model.q2);
    let units: Vec<&str> = model.params.iter().map(|p| p.unit.as_str()).collect();
    let pstr: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
    let defaults = match &model.control {
        Some(c) => {
            let na = model.n_active();
            let fl = |v: &[f64]| -> Vec<TokenStream> { v.iter().map(|x| float(*x)).collect() };
            let vector = |v: &[f64]| {
                let v = fl(v);
                quote!(Vector::<#n>::from_row_slice(&[#(#v),*]))
            };
            let up1 = vector(&c.upright[..na]);
            let up2 = float(c.upright[na]);
            let et = match c.energy_target {
                Some(et) => em.render(et, &FastMap::default(), Scope::Method).0,
                None => quote!(System::<#n>::potential(self, &upright_q1, upright_q2)),
            };
            let option = |v: Option<TokenStream>| match v {
                Some(v) => quote!(Some(#v)),
                None => quote!(None),
            };
            let start = option(c.initial_state.as_ref().map(|x| {
                let (q1, q2, q1d, q2d) = (
                    vector(&x[..na]),
                    float(x[na]),
                    vector(&x[na + 1..2 * na + 1]),
                    float(x[2 * na + 1]),
                );
                quote!(dynamics_api::Start { q1: #q1, q2: #q2, q1dot: #q1d, q2dot: #q2d })
            }));
            let gains = option(c.gains.as_ref().map(|(kp, kd, kc, ke)| {
                let (kp, kd, kc, ke) = (vector(kp), vector(kd), vector(kc), float(*ke));
                quote!(dynamics_api::DefaultGains { kp: #kp, kd: #kd, kc: #kc, ke: #ke })
            }));
            let [se, sa, sq] = c.switch.map(|x| option(x.map(float)));
            let slice = |v: &Option<Vec<f64>>| {
                option(v.as_ref().map(|v| {
                    let v = fl(v);
                    quote!(&[#(#v),*])
                }))
            };
            let (lq, lr) = (slice(&c.lqr_q), slice(&c.lqr_r));
            let tl = option(c.torque_limit.map(float));
            let law = option(c.swing_law.map(|l| match l {
                crate::desc::SwingLawName::LevelSet => quote!(dynamics_api::SwingLawKind::LevelSet),
                crate::desc::SwingLawName::Spong => quote!(dynamics_api::SwingLawKind::Spong),
            }));
            let spong = option(c.spong.as_ref().map(|g| {
                let (kp, kd, ke, sat) = (vector(&g.kp), vector(&g.kd), vector(&g.ke), float(g.sat));
                quote!(dynamics_api::SpongGains { kp: #kp, kd: #kd, ke: #ke, sat: #sat })
            }));
            let rig = option(c.rig.as_deref().map(|w| quote!(#w)));
            let travel = option(c.travel.as_deref().map(|w| quote!(#w)));
            quote! {
                let upright_q1 = #up1;
                let upright_q2 = #up2;
                Some(Defaults {
                    energy_target: #et,
                    upright_q1,
                    upright_q2,
                    initial_state: #start,
                    gains: #gains,
                    switch_energy: #se,
                    switch_angle: #sa,
                    switch_q1: #sq,
                    lqr_q: #lq,
                    lqr_r: #lr,
                    torque_limit: #tl,
                    swing_law: #law,
                    spong: #spong,
                    rig: #rig,
                    travel: #travel,
                })
            }
        }
        None => quote!(None),
    };
    let params_doc =
        format!("Physical parameters of [`{tyname}`], with the description's values as `Default`.");
    let info_name = format_ident!("{}_INFO", to_upper_snake(tyname));
    let trig = em.trig_used.get().then(|| quote!(trig,));
    let file = quote! {
        use dynamics_api::{#trig Defaults, Linearization, Matrix, ParamInfo, System, SystemInfo, Terms, Vector};
        use nalgebra::{SMatrix, SVector};

        #[doc = #params_doc]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct #params_ty {
            #(#[doc = #pdocs] pub #pnames: f64,)*
        }

        impl Default for #params_ty {
            fn default() -> Self {
                Self { #(#pnames: #pvals,)* }
            }
        }

        #[doc = #doc_attr]
        ///
        #[doc = #source]
        ///
        #[doc = #header]
        #[derive(Debug, Clone, PartialEq)]
        pub struct #ty {
            params: #params_ty,
            #(#[doc = #ldocs] pub #lnames: f64,)*
            /// Parameter-only subexpressions, computed once in `new`:
            #(#[doc = #kdocs])*
            k: [f64; #nk],
        }

        /// Static facts about the system.
        pub static #info_name: SystemInfo = SystemInfo {
            name: #cli,
            type_name: #tyname,
            doc: #doc,
            source: #raw_source,
            active: &[#(#active),*],
            passive: #passive,
            params: &[#(ParamInfo { name: #pstr, default: #pvals, unit: #units }),*],
        };

        #drawing_static

        impl Default for #ty {
            fn default() -> Self {
                Self::new(#params_ty::default())
            }
        }

        impl #ty {
            /// Builds the system, computing the lumped parameters once.
            pub fn new(params: #params_ty) -> Self {
                #(#pbinds)*
                #(let #lnames = #ldefs;)*
                #(#kstmts)*
                Self { params, #(#lnames,)* k: [#(#kexprs),*] }
            }

            /// The physical parameters.
            pub fn params(&self) -> &#params_ty {
                &self.params
            }

            #(#methods)*
        }

        impl System<#n> for #ty {
            fn info(&self) -> &'static SystemInfo {
                &#info_name
            }

            fn terms(&self, q1: &Vector<#n>, q2: f64, q1dot: &Vector<#n>, q2dot: f64) -> Terms<#n> {
                #ty::terms(self, q1, q2, q1dot, q2dot)
            }

            fn potential(&self, q1: &Vector<#n>, q2: f64) -> f64 {
                #ty::potential(self, q1, q2)
            }

            fn defaults(&self) -> Option<Defaults<#n>> {
                #defaults
            }

            #parameters_fn

            fn with_parameters(&self, values: &[f64]) -> Option<Self> {
                let [#(#pnames),*] = values else {
                    return None;
                };
                Some(Self::new(#params_ty { #(#pnames: *#pnames),* }))
            }

            fn linearize(&self, q1: &Vector<#n>, q2: f64, q1dot: &Vector<#n>, q2dot: f64, u: &Vector<#n>) -> Linearization<#n> {
                #ty::linearize(self, q1, q2, q1dot, q2dot, u)
            }

            #drawing_impl

            #extra_impl
        }
    };
    let parsed: syn::File = match syn::parse2(file.clone()) {
        Ok(f) => f,
        Err(e) => return format!("compile_error!({:?});\n// {file}", e.to_string()),
    };
    let body = prettyplease::unparse(&parsed);
    let mut out = format!(
        "// @generated by dynamics-gen from {}. Do not edit: change the description and rebuild.\n",
        model.cli_name
    );
    out.push_str(&body);
    out
}

/// A text from a description as a doc attribute: control characters other than newlines and
/// tabs (a carriage return above all, which Rust refuses in a doc comment) become spaces. The
/// same text in a string literal keeps them (`quote` escapes it).
pub fn doc_text(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() && c != '\n' && c != '\t' {
                ' '
            } else {
                c
            }
        })
        .collect()
}
