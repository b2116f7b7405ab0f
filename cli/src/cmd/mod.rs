//! One module per command.

pub mod check_gains;
pub mod compare;
pub mod eval;
pub mod generate;
pub mod import;
pub mod merge;
pub mod plot_tradeoff;
pub mod simulate;
pub mod sweep;
pub mod systems;
pub mod tune;

/// The error for a system name that is not generated.
pub fn unknown(name: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "unknown system `{name}`; known: {}",
        systems::names().join(", ")
    )
}

/// Calls `visitor` with the system `name`: a built-in one, or a description file (a name
/// ending in `.toml`, `[urdf]` ones too) run through the interpreted symbolic model, with
/// no build; the latter says so on stderr, with its cost per evaluation.
pub fn visit<V: dynamics_api::Visitor>(name: &str, visitor: V) -> anyhow::Result<V::Output> {
    if !name.ends_with(".toml") {
        return ::systems::visit(name, visitor).ok_or_else(|| unknown(name));
    }
    let model = dynamics_gen::load_file(std::path::Path::new(name))?;
    dynamics_gen::interpreted::visit(&model, Announce(visitor)).map_err(anyhow::Error::msg)
}

/// Says how an interpreted system is computed before the command runs.
struct Announce<V>(V);

impl<V: dynamics_api::Visitor> dynamics_api::Visitor for Announce<V> {
    type Output = V::Output;
    fn visit<const N: usize, S: dynamics_api::System<N> + Clone + Send + Sync + 'static>(
        self,
        system: &S,
    ) -> V::Output {
        if let Some(how) = system.evaluation() {
            eprintln!("{}: {how}", system.info().name);
        }
        self.0.visit::<N, S>(system)
    }
}
