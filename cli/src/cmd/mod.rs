//! One module per command.

pub mod check_gains;
pub mod compare;
pub mod eval;
pub mod generate;
pub mod import;
pub mod merge;
pub mod plot_tradeoff;
pub mod replay;
pub mod simulate;
pub mod sweep;
pub mod systems;
pub mod tune;

use dynamics_api::{AnySystem, System, Visitor};

/// The error for a system name that is not generated.
pub fn unknown(name: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "unknown system `{name}`; known: {}",
        crate::registry().names.join(", ")
    )
}

/// The built-in system `name`, erased.
pub fn built(name: &str) -> anyhow::Result<AnySystem> {
    let systems = crate::registry();
    (systems.get)(name).ok_or_else(|| {
        if systems.names.contains(&name) {
            anyhow::anyhow!(
                "`{name}` has more than {} active coordinates, the most the command line takes",
                AnySystem::MAX_ACTIVE
            )
        } else {
            unknown(name)
        }
    })
}

/// Calls `visitor` with the system `name`: a built-in one, or a description file (a name
/// ending in `.toml`, `[urdf]` ones too) run through the interpreted symbolic model, with
/// no build; the latter says so on stderr, with its cost per evaluation. Either way the
/// visitor sees an [`dynamics_api::Erased`] system: it is compiled once per `N`.
pub fn visit<V: Visitor>(name: &str, visitor: V) -> anyhow::Result<V::Output> {
    if !name.ends_with(".toml") {
        return Ok(built(name)?.visit(visitor));
    }
    Ok(resolve(name)?.visit(Announce(visitor)))
}

/// The system `name` as [`visit`] finds it: a built-in one, or a description file (a name
/// ending in `.toml`) loaded into the interpreted model.
pub fn resolve(name: &str) -> anyhow::Result<AnySystem> {
    if !name.ends_with(".toml") {
        return built(name);
    }
    let model = dynamics_gen::load_file(std::path::Path::new(name))?;
    let system = dynamics_gen::interpreted::visit(&model, Erase).map_err(anyhow::Error::msg)?;
    system.ok_or_else(|| {
        anyhow::anyhow!(
            "{name}: more than {} active coordinates",
            AnySystem::MAX_ACTIVE
        )
    })
}

/// Erases a system's type.
struct Erase;

impl Visitor for Erase {
    type Output = Option<AnySystem>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        system: &S,
    ) -> Option<AnySystem> {
        AnySystem::new(system.clone())
    }
}

/// Says how an interpreted system is computed before the command runs.
struct Announce<V>(V);

impl<V: Visitor> Visitor for Announce<V> {
    type Output = V::Output;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        system: &S,
    ) -> V::Output {
        if let Some(how) = system.evaluation() {
            eprintln!("{}: {how}", system.info().name);
        }
        self.0.visit::<N, S>(system)
    }
}
