//! `plant`: the physics plant, its substeps and contacts, and whether it supports the
//! cell's coupling.

use super::check::{Check, Result};
use crate::limits::MAX_SUBSTEPS;
use crate::{Coupling, PlantKind, PlantSpec, raw};

pub(super) fn plant(
    c: &Check<'_>,
    raw: Option<&raw::Plant>,
    coupling: Coupling,
) -> Result<PlantSpec> {
    let Some(raw) = raw else {
        return Ok(PlantSpec::default());
    };
    let kind = raw.kind.unwrap_or_default();
    let mut spec = PlantSpec::of(kind);
    if let Some(n) = raw.substeps {
        if !(1..=MAX_SUBSTEPS).contains(&n) {
            return Err(c.err(
                "plant.substeps",
                format!("must be a whole number from 1 to {MAX_SUBSTEPS}, got {n}"),
            ));
        }
        spec.substeps = n as usize;
    }
    if let Some(on) = raw.contacts {
        if kind == PlantKind::Exact {
            return Err(c.err(
                "plant.contacts",
                "the exact plant has no contacts (bodies pass through each other): use kind = \"rapier\"",
            ));
        }
        spec.contacts = on;
    }
    if !kind.supports(coupling) {
        return Err(c.err(
            "coupling",
            format!(
                "continuous coupling re-evaluates the controller within a step, which the {} plant cannot: use coupling = \"sampled\"",
                kind.name()
            ),
        ));
    }
    Ok(spec)
}
