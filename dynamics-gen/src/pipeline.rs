//! A description to a checked model: lowering and derivation ([`crate::model`]), then the
//! checks that take the model ([`crate::check`], [`crate::conventions`]) and its drawing
//! ([`crate::drawing`]). Data flows one way: none of those modules imports this one, and the
//! model imports none of them.

use crate::desc::{DescError, Description};
use crate::model::{lower, Lowered, Model};

impl Model {
    /// Lowers a parsed description, derives the dynamics, and checks `M` (symmetry,
    /// positive definiteness at sampled states) and Assumption 1 (periodicity in `q2`).
    pub fn from_description(desc: &Description) -> Result<Model, DescError> {
        Model::from_description_with(desc, true)
    }

    /// [`Model::from_description`]; `one_division` false derives `B` and `A` for one or two
    /// active coordinates in the textbook order (`1 / M22`, then `S^-1`), for comparisons.
    pub fn from_description_with(
        desc: &Description,
        one_division: bool,
    ) -> Result<Model, DescError> {
        crate::check::check_size(desc)?;
        let mut model = Model::derive_with(lower(desc)?, one_division)?;
        model.drawing = crate::drawing::derive(&mut model, desc)?;
        Ok(model)
    }

    /// Derives the dynamics of a lowered system and checks it: masses nonnegative, body
    /// inertias symmetric positive semidefinite, `M` positive definite at sampled states,
    /// Assumption 1 (periodicity in `q2`), the model's own checks and the `[control]` table.
    pub fn derive(low: Lowered) -> Result<Model, DescError> {
        Model::derive_with(low, true)
    }

    /// [`Model::derive`], with the choice of [`Model::from_description_with`].
    pub fn derive_with(low: Lowered, one_division: bool) -> Result<Model, DescError> {
        let (mut model, spans) = Model::derive_unchecked(low, one_division)?;
        crate::check::check_model(
            &model,
            &crate::check::Spans {
                m: &spans.m,
                f: &spans.f,
            },
        )?;
        crate::conventions::check(&mut model)?;
        Ok(model)
    }
}
