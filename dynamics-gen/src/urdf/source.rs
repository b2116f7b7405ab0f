//! A description's `[urdf]` table, resolved: the URDF file read and its tree parsed, and its
//! lowering into the model's rigid bodies.

use super::import::Extra;
use super::tree::Tree;
use crate::body::{Frame, RigidBody};
use crate::desc::{Description, Span};
use crate::expr::{Graph, Id};
use std::collections::HashMap;
use std::path::PathBuf;

/// The `[urdf]` table of a description, with the file it names read and parsed.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// The URDF file, as resolved (relative to the description's folder).
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// Its kinematic tree, with the description's joints as coordinates.
    pub tree: Tree,
    /// Gravity in the world frame (m/s^2).
    pub gravity: [f64; 3],
    /// The `file` value in the description (where errors about the bodies point).
    pub span: Span,
}

impl Source {
    /// Every link with an `<inertial>` as a spatial rigid body, in the graph `g`, with the
    /// coordinates `q` (`[q1.., q2]`) and the parameters' nodes by name.
    pub fn bodies(&self, g: &mut Graph, q: &[Id], names: &HashMap<String, Id>) -> Vec<RigidBody> {
        // The description declares every link parameter (see `Tree::params`).
        super::symbolic::bodies(g, &self.tree, q, &mut |_, name| names[name])
            .into_iter()
            .map(|b| RigidBody {
                name: format!("link `{}`", self.tree.links[b.link].name),
                mass: b.mass,
                com: b.com.to_vec(),
                frame: Frame::Spatial {
                    rotation: b.rotation,
                    inertia: b.inertia,
                },
                span: self.span,
            })
            .collect()
    }

    /// The description `desc` (which holds this table) as text with `[[body]]` entries
    /// instead: the same coordinates and parameters in the same order with the same values
    /// (the file's, except those `[parameters]` overrides, as [`Description::params`] holds
    /// them), its lumped parameters and `F` as written.
    pub fn equivalent(&self, desc: &Description) -> String {
        let slice = |s: Span| desc.text.get(s.start..s.end).unwrap_or("").to_string();
        let n_link_params = self.tree.params().len().min(desc.params.len());
        let extra = Extra {
            overrides: desc.params[..n_link_params]
                .iter()
                .filter(|p| desc.overridden.contains(&p.name.value))
                .map(|p| (p.name.value.clone(), p.value.value))
                .collect(),
            params: desc.params[n_link_params..]
                .iter()
                .map(|p| (p.name.value.clone(), p.value.value, p.unit.value.clone()))
                .collect(),
            lumped: desc
                .lumped
                .iter()
                .map(|l| (l.name.value.clone(), slice(l.expr.span())))
                .collect(),
            f: desc.potential.f.as_ref().map(|f| slice(f.span())),
        };
        let file = self.path.display().to_string();
        let mut text = super::import::description_with(
            &self.tree,
            self.gravity,
            &file,
            &format!("the [urdf] table of {}", desc.path),
            &extra,
        );
        // Keep the system's own names.
        text = text.replacen(
            &format!("name = {:?}\n", super::import::type_name(&self.tree)),
            &format!("name = {:?}\n", desc.name.value),
            1,
        );
        text
    }

    /// Gravity as constants of `g` (the decimals as written, exactly).
    pub fn gravity(&self, g: &mut Graph) -> Vec<Id> {
        self.gravity
            .iter()
            .map(|&x| g.num(super::symbolic::decimal(x)))
            .collect()
    }
}
