//! The emitter's pipeline: the model's expressions through normal form, CSE and lowering into
//! the methods' blocks, the captured tapes, and the statistics (what `emit_with` runs).

use super::*;

/// [`emit_with`]; `code` is `Some(std)` to assemble and format the file (for a crate with
/// `std` or without), `None` to skip it. Returns what the tapes are lowered from too.
pub(super) fn emit_inner(model: &Model, trig: Trig, code: Option<bool>) -> (Emitted, Captured) {
    let mut cap = Captured::default();
    let mut em = Emitter::new(model, trig);
    let na = model.n_active();
    let n = na + 1;
    let g = &mut em.g;
    // Implicit differentiation of M(q) qdd + h(q, qd) = [u; 0]: column k of
    // M d(qdd)/dx_k = -(dM/dx_k qdd + dh/dx_k), with qdd bound to numbers at run time.
    let qdd_ids: Vec<Id> = em.qdd.iter().map(|&s| g.sym(s)).collect();
    let mut jac = Vec::with_capacity(n * 2 * n);
    let coords = model.coords();
    let vels = model.velocities();
    for i in 0..n {
        for &qk in &coords {
            let mut items = Vec::new();
            for (j, &qdd_j) in qdd_ids.iter().enumerate() {
                let d = g.diff(model.m[i][j], qk);
                items.push(g.mul(d, qdd_j));
            }
            items.push(g.diff(model.h[i], qk));
            jac.push(g.sum(&items));
        }
        for &vk in &vels {
            jac.push(g.diff(model.h[i], vk));
        }
    }
    let (b, a): (Vec<Id>, Vec<Id>) = (model.b.iter().flatten().copied().collect(), model.a.clone());
    let raw = Roots {
        m11: (0..na)
            .flat_map(|i| (0..na).map(move |j| (i, j)))
            .map(|(i, j)| model.m[i][j])
            .collect(),
        m12: (0..na).map(|i| model.m[i][na]).collect(),
        m22: model.m[na][na],
        h1: model.h[..na].to_vec(),
        h2: model.h[na],
        b,
        a,
        f: model.f,
        e: model.e,
        m_full: model.m.iter().flatten().copied().collect(),
        jac,
    };
    let before = |g: &Graph, roots: &[Id]| cse::tree_ops(g, roots);
    let state: Vec<Sym> = coords.iter().chain(&vels).chain(&em.qdd).copied().collect();
    let mut abstraction = Abstraction::new(state);
    let mut lower_all = |em: &mut Emitter, v: &[Id]| -> Vec<Id> {
        v.iter()
            .map(|&id| {
                let l = em.lowering.lower(&mut em.g, id);
                abstraction.rewrite(&mut em.g, l)
            })
            .collect()
    };
    let l = Roots {
        m11: lower_all(&mut em, &raw.m11),
        m12: lower_all(&mut em, &raw.m12),
        m22: lower_all(&mut em, &[raw.m22])[0],
        h1: lower_all(&mut em, &raw.h1),
        h2: lower_all(&mut em, &[raw.h2])[0],
        b: lower_all(&mut em, &raw.b),
        a: lower_all(&mut em, &raw.a),
        f: lower_all(&mut em, &[raw.f])[0],
        e: lower_all(&mut em, &[raw.e])[0],
        m_full: lower_all(&mut em, &raw.m_full),
        jac: lower_all(&mut em, &raw.jac),
    };
    // Damping, then friction, per coordinate: only for a model that has some, so that the
    // code of every other model stays as it was.
    let dissipation: Vec<Id> = if model.has_dissipation() {
        let roots = cat_ids(&[&model.damping, &model.friction]);
        lower_all(&mut em, &roots)
    } else {
        Vec::new()
    };
    // Reciprocals exist as nodes, so that a divisor shared by several products can be
    // inverted once (see `Emitter::block`).
    let every: Vec<Id> = [
        &l.m11,
        &l.m12,
        &l.h1,
        &l.b,
        &l.a,
        &l.m_full,
        &l.jac,
        &dissipation,
    ]
    .iter()
    .flat_map(|v| v.iter().copied())
    .chain([l.m22, l.h2, l.f, l.e])
    .collect();
    for id in em.g.topo(&every) {
        if let Node::Mul(fs) = em.g.node(id).clone() {
            for &(b, e) in fs.iter() {
                if e.is_negative() {
                    em.g.pow(b, e);
                }
            }
        }
    }
    for (i, &(k, def)) in abstraction.consts.iter().enumerate() {
        let id = em.g.sym(k);
        em.hoisted.insert(id, i);
        em.consts.push(def);
    }

    let mut stats = Stats {
        precomputed: em.hoisted.len(),
        nodes: em.g.len(),
        non_finite: crate::check::non_finite_constant(&em.g, &every).is_some()
            || crate::check::non_finite_constant(&em.g, &em.consts).is_some(),
        ..Stats::default()
    };
    let cat =
        |parts: &[&[Id]]| -> Vec<Id> { parts.iter().flat_map(|p| p.iter().copied()).collect() };

    let mut methods = Vec::new();
    let ty = format_ident!("{}", model.type_name);
    let nlit = proc_macro2::Literal::usize_unsuffixed(na);
    let nfull = proc_macro2::Literal::usize_unsuffixed(n);
    let ncols = proc_macro2::Literal::usize_unsuffixed(2 * n);

    // Simple methods: one block, one return expression built from the block's outputs.
    let specs: [MethodSpec; 9] = [
        ("m11", "Active block of the mass matrix, `M11(q)`.", &l.m11, &raw.m11, false, Shape::Matrix),
        ("m12", "Coupling block of the mass matrix, `M12(q)`.", &l.m12, &raw.m12, false, Shape::Vector),
        ("m22", "Passive block of the mass matrix, `M22(q)`.", std::slice::from_ref(&l.m22), std::slice::from_ref(&raw.m22), false, Shape::Scalar),
        ("h1", "Coriolis, centrifugal and gravity terms of the active equations, eq. (8a).", &l.h1, &raw.h1, true, Shape::Vector),
        ("h2", "Coriolis, centrifugal and gravity term of the passive equation, eq. (8b).", std::slice::from_ref(&l.h2), std::slice::from_ref(&raw.h2), true, Shape::Scalar),
        ("potential", "Potential energy `F(q)`.", std::slice::from_ref(&l.f), std::slice::from_ref(&raw.f), false, Shape::Scalar),
        ("energy", "Total mechanical energy `E = 1/2 qd' M qd + F`, eq. (2).", std::slice::from_ref(&l.e), std::slice::from_ref(&raw.e), true, Shape::Scalar),
        ("b", "Inverse Schur complement `B = (M11 - M12 M12' / M22)^-1`, eq. (10); a Cholesky factorization written out for three or more active coordinates (NaN if `S` is not positive definite).", &l.b, &raw.b, false, Shape::Matrix),
        ("a", "Drift of the active accelerations `A = B (M12 h2 / M22 - h1)`, eq. (11).", &l.a, &raw.a, true, Shape::Vector),
    ];
    for &(name, doc, roots, raw_roots, velocities, shape) in &specs {
        // The tapes take `potential` alone of these (none of them changes the graph).
        if code.is_none() && name != "potential" {
            continue;
        }
        let mut named = FastMap::default();
        let mut taken = FastSet::default();
        let (inputs, used) = em.bind_inputs(roots);
        let labels = labels_for(name, shape, na);
        let blk = em.block(roots, &labels, &mut named, &mut taken, Scope::Method);
        if name == "potential" {
            cap.potential = BlockTokens::from(&blk);
        }
        stats.functions.push(FnStats {
            name: name.into(),
            ops_before: before(&em.g, raw_roots),
            ops_after: blk.ops,
        });
        let exprs = &blk.exprs;
        let (ret_ty, ret) = match shape {
            Shape::Matrix => (
                quote!(Matrix<#nlit>),
                quote!(Matrix::<#nlit>::from_row_slice(&[#(#exprs),*])),
            ),
            Shape::Vector => (
                quote!(Vector<#nlit>),
                quote!(Vector::<#nlit>::from_row_slice(&[#(#exprs),*])),
            ),
            Shape::Scalar => (quote!(f64), quote!(#(#exprs)*)),
        };
        let args = signature(used, velocities, &nlit);
        let doc = format!(" {doc}");
        let name = ident(name);
        let stmts = blk.stmts;
        methods.push(quote! {
            #[doc = #doc]
            pub fn #name(&self, #args) -> #ret_ty {
                #(#inputs)*
                #(#stmts)*
                #ret
            }
        });
    }
    // `terms`: everything at once (and `terms_x4`, the same at four states in SIMD lanes).
    let (mut x4_method, mut x4_item) = (None, None);
    {
        let roots = cat(&[
            &l.m11,
            &l.m12,
            &[l.m22],
            &l.h1,
            &[l.h2],
            &[l.f],
            &[l.e],
            &l.b,
            &l.a,
        ]);
        let raw_roots = cat(&[
            &raw.m11,
            &raw.m12,
            &[raw.m22],
            &raw.h1,
            &[raw.h2],
            &[raw.f],
            &[raw.e],
            &raw.b,
            &raw.a,
        ]);
        let mut named = FastMap::default();
        let mut taken = FastSet::default();
        let (inputs, used) = em.bind_inputs(&roots);
        let labels: Vec<String> = [
            ("m11", Shape::Matrix),
            ("m12", Shape::Vector),
            ("m22", Shape::Scalar),
            ("h1", Shape::Vector),
            ("h2", Shape::Scalar),
            ("potential", Shape::Scalar),
            ("energy", Shape::Scalar),
            ("b", Shape::Matrix),
            ("a", Shape::Vector),
        ]
        .iter()
        .flat_map(|&(n, k)| labels_for(n, k, na))
        .collect();
        if em.trig != Trig::Std && code.is_some() {
            let (method, item) = lanes::terms_x4(&em, &roots, &labels, na);
            x4_method = Some(method);
            x4_item = Some(item);
        }
        let blk = em.block(&roots, &labels, &mut named, &mut taken, Scope::Method);
        cap.terms = BlockTokens::from(&blk);
        stats.functions.push(FnStats {
            name: "terms".into(),
            ops_before: before(&em.g, &raw_roots),
            ops_after: blk.ops,
        });
        let x = &blk.exprs;
        let mut at = 0;
        let mut take = |k: usize| {
            let v = x[at..at + k].to_vec();
            at += k;
            v
        };
        let m11 = take(na * na);
        let m12 = take(na);
        let m22 = take(1);
        let h1 = take(na);
        let h2 = take(1);
        let f = take(1);
        let e = take(1);
        let stmts = blk.stmts;
        let (b, a) = (take(na * na), take(na));
        let args = signature(used, true, &nlit);
        let (m22, h2, f, e) = (
            field("m22", &m22[0]),
            field("h2", &h2[0]),
            field("potential", &f[0]),
            field("energy", &e[0]),
        );
        methods.push(quote! {
            /// Every term at once, sharing subexpressions (see [`Terms`]).
            pub fn terms(&self, #args) -> Terms<#nlit> {
                #(#inputs)*
                #(#stmts)*
                Terms {
                    m11: Matrix::<#nlit>::from_row_slice(&[#(#m11),*]),
                    b: Matrix::<#nlit>::from_row_slice(&[#(#b),*]),
                    a: Vector::<#nlit>::from_row_slice(&[#(#a),*]),
                    m12: Vector::<#nlit>::from_row_slice(&[#(#m12),*]),
                    #m22,
                    h1: Vector::<#nlit>::from_row_slice(&[#(#h1),*]),
                    #h2,
                    #f,
                    #e,
                }
            }
        });
        methods.extend(x4_method);
    }

    // `linearize`: implicit differentiation with a numeric Cholesky solve.
    {
        let mut named = FastMap::default();
        let mut taken = FastSet::default();
        let first = cat(&[&l.m_full, &l.h1, &[l.h2]]);
        let all_roots = cat(&[&first, &l.jac]);
        let (inputs, used) = em.bind_inputs(&all_roots);
        let labels: Vec<String> = (0..n)
            .flat_map(|i| (0..n).map(move |j| format!("m_{i}_{j}")))
            .chain((0..n).map(|i| format!("h_{i}")))
            .collect();
        let blk1 = em.block(&first, &labels, &mut named, &mut taken, Scope::Method);
        for (i, &q) in em.qdd.iter().enumerate() {
            let id = em.g.node_id(&Node::Sym(q)).unwrap_or(Id(0));
            let n = format_ident!("qdd_{}", i);
            named.insert(id, quote!(#n));
        }
        let blk2 = em.block(&l.jac, &[], &mut named, &mut taken, Scope::Method);
        cap.mh = BlockTokens::from(&blk1);
        cap.jac = BlockTokens::from(&blk2);
        let raw_roots = cat(&[&raw.m_full, &raw.h1, &[raw.h2], &raw.jac]);
        stats.functions.push(FnStats {
            name: "linearize".into(),
            ops_before: before(&em.g, &raw_roots),
            ops_after: blk1.ops + blk2.ops,
        });
        let m_exprs = &blk1.exprs[..n * n];
        let h_exprs = &blk1.exprs[n * n..];
        let rhs: Vec<TokenStream> = (0..n)
            .map(|i| {
                let h = &h_exprs[i];
                if i < na {
                    let i = proc_macro2::Literal::usize_unsuffixed(i);
                    quote!(u[#i] - (#h))
                } else {
                    quote!(-(#h))
                }
            })
            .collect();
        // Only the accelerations that the Jacobian uses (none when `M` is constant).
        let in_jac: std::collections::HashSet<Id> = em.g.topo(&l.jac).into_iter().collect();
        let qdd_binds: Vec<TokenStream> = (0..n)
            .filter(|&i| {
                em.g.node_id(&Node::Sym(em.qdd[i]))
                    .is_some_and(|id| in_jac.contains(&id))
            })
            .map(|i| {
                let nm = format_ident!("qdd_{}", i);
                let i = proc_macro2::Literal::usize_unsuffixed(i);
                quote!(let #nm = qdd[#i];)
            })
            .collect();
        let jac_exprs = &blk2.exprs;
        let eye: Vec<TokenStream> = (0..n)
            .flat_map(|i| (0..na).map(move |j| if i == j { float(1.0) } else { float(0.0) }))
            .collect();
        let (s1, s2) = (blk1.stmts, blk2.stmts);
        let args = signature(used, true, &nlit);
        let na_lit = nlit.clone();
        let last_col = proc_macro2::Literal::usize_unsuffixed(2 * na + 1);
        methods.push(quote! {
            /// Jacobians of the open-loop accelerations (9a)-(9b) with respect to the state and
            /// the input. Computed by implicit differentiation of `M(q) qdd + h(q, qd) = [u; 0]`:
            /// `M d(qdd)/dx = -(dM/dx qdd + dh/dx)` and `M d(qdd)/du = [I; 0]`, with the symbolic
            /// derivatives of `M` and `h` and one numeric Cholesky factorization of `M`
            /// (never a symbolic inverse). NaN if `M` is not positive definite.
            pub fn linearize(&self, #args, u: &Vector<#nlit>) -> Linearization<#nlit> {
                #(#inputs)*
                #(#s1)*
                let m = SMatrix::<f64, #nfull, #nfull>::from_row_slice(&[#(#m_exprs),*]);
                let Some(chol) = m.cholesky() else {
                    return Linearization::<#nlit>::nan();
                };
                let qdd = chol.solve(&SVector::<f64, #nfull>::from_row_slice(&[#(#rhs),*]));
                #(#qdd_binds)*
                #(#s2)*
                let jx = -chol.solve(&SMatrix::<f64, #nfull, #ncols>::from_row_slice(&[#(#jac_exprs),*]));
                let ju = chol.solve(&SMatrix::<f64, #nfull, #na_lit>::from_row_slice(&[#(#eye),*]));
                Linearization {
                    q1dd: qdd.fixed_rows::<#na_lit>(0).into_owned(),
                    q2dd: qdd[#na_lit],
                    dq1dd_dq1: jx.fixed_view::<#na_lit, #na_lit>(0, 0).into_owned(),
                    dq1dd_dq2: jx.fixed_view::<#na_lit, 1>(0, #na_lit).into_owned(),
                    dq1dd_dq1dot: jx.fixed_view::<#na_lit, #na_lit>(0, #nfull).into_owned(),
                    dq1dd_dq2dot: jx.fixed_view::<#na_lit, 1>(0, #last_col).into_owned(),
                    dq1dd_du: ju.fixed_view::<#na_lit, #na_lit>(0, 0).into_owned(),
                    dq2dd_dq1: jx.fixed_view::<1, #na_lit>(#na_lit, 0).transpose(),
                    dq2dd_dq2: jx[(#na_lit, #na_lit)],
                    dq2dd_dq1dot: jx.fixed_view::<1, #na_lit>(#na_lit, #nfull).transpose(),
                    dq2dd_dq2dot: jx[(#na_lit, #last_col)],
                    dq2dd_du: ju.fixed_view::<1, #na_lit>(#na_lit, 0).transpose(),
                }
            }
        });
    }

    let mut trait_items = TokenStream::new();
    trait_items.extend(x4_item);
    if !dissipation.is_empty() {
        let mut named = FastMap::default();
        let mut taken = FastSet::default();
        let labels: Vec<String> = ["damping", "friction"]
            .iter()
            .flat_map(|k| (0..n).map(move |i| format!("{k}_{i}")))
            .collect();
        let blk = em.block(&dissipation, &labels, &mut named, &mut taken, Scope::Method);
        cap.dissipation = Some(BlockTokens::from(&blk));
        stats.functions.push(FnStats {
            name: "dissipation".into(),
            ops_before: before(&em.g, &cat_ids(&[&model.damping, &model.friction])),
            ops_after: blk.ops,
        });
        let x = &blk.exprs;
        let (d1, d2, f1, f2) = (&x[..na], &x[na], &x[n..n + na], &x[n + na]);
        let stmts = blk.stmts;
        methods.push(quote! {
            /// Viscous damping and Coulomb friction per coordinate (see
            /// [`dynamics_api::Dissipation`]).
            pub fn dissipation(&self) -> dynamics_api::Dissipation<#nlit> {
                #(#stmts)*
                dynamics_api::Dissipation {
                    damping_q1: Vector::<#nlit>::from_row_slice(&[#(#d1),*]),
                    damping_q2: #d2,
                    friction_q1: Vector::<#nlit>::from_row_slice(&[#(#f1),*]),
                    friction_q2: #f2,
                }
            }
        });
        trait_items.extend(quote! {
            fn dissipation(&self) -> Option<dynamics_api::Dissipation<#nlit>> {
                Some(#ty::dissipation(self))
            }
        });
    }
    if !model.overridden.is_empty() {
        let names = &model.overridden;
        trait_items.extend(quote! {
            fn overridden(&self) -> &'static [&'static str] {
                &[#(#names),*]
            }
        });
    }
    let drawing = points::emit(&mut em, &nlit);
    methods.extend(drawing.methods.iter().cloned());
    cap.points = drawing.block.clone();
    // `new`, as `assemble` writes it: the lumped definitions, then the block of `k`.
    let mut named = FastMap::default();
    let mut taken = FastSet::default();
    cap.lumped = model
        .lumped
        .iter()
        .map(|l| em.render(l.def, &named, Scope::Constructor).0)
        .collect();
    let hoisted = em.consts.clone();
    cap.k = BlockTokens::from(&em.block(&hoisted, &[], &mut named, &mut taken, Scope::Constructor));
    cap.energy_target = model
        .control
        .as_ref()
        .and_then(|c| c.energy_target)
        .map(|et| em.render(et, &FastMap::default(), Scope::Method).0);
    cap.state_names = em.state_names.clone();
    cap.n_symbols = em.g.n_symbols();
    let code = match code {
        Some(std) => assemble(&em, &ty, &nlit, methods, &drawing, &trait_items, std),
        None => String::new(),
    };
    (Emitted { code, stats }, cap)
}

fn cat_ids(parts: &[&[Id]]) -> Vec<Id> {
    parts.iter().flat_map(|p| p.iter().copied()).collect()
}
