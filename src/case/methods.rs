//! Reading a method choice from a dictionary: `family { type NAME; params; }`, the shorthand
//! `family NAME;`, or the family default when absent. Names, keys, required parameters and
//! ranges are checked against the method's declaration in [`crate::registry`], with
//! file:line:col; the method's own builder then makes the solver's parameter type.

use super::foam::{Dict, FoamError};
use super::warning::Warning;
use crate::registry::{Default, Family, FamilyInfo, Method, Params};

/// The solver's method families, in the order a step uses them.
pub static SOLVER_FAMILIES: &[&dyn FamilyInfo] = &[
    &crate::kernel::FAMILY,
    &crate::solver::pressure_solver::FAMILY,
    &crate::solver::eos::FAMILY,
    &crate::solver::density_diffusion::FAMILY,
    &crate::solver::pressure_force::FAMILY,
    &crate::solver::viscosity::FAMILY,
    &crate::solver::surface_tension::FAMILY,
    &crate::solver::boundary::FAMILY,
    &crate::solver::boundary::friction::FAMILY,
    &crate::solver::integrator::FAMILY,
    &crate::solver::shifting::FAMILY,
    &crate::solver::settling::FAMILY,
];

/// The surface reconstruction's method families (`system/surfaceDict`).
pub static SURFACE_FAMILIES: &[&dyn FamilyInfo] = &[
    &crate::surface::FAMILY,
    &crate::surface::spray::FAMILY,
    &crate::surface::postprocess::DECIMATION,
    &crate::surface::postprocess::FAMILY,
];

/// Looks up a family by key.
pub fn family(key: &str) -> Option<&'static dyn FamilyInfo> {
    SOLVER_FAMILIES
        .iter()
        .chain(SURFACE_FAMILIES.iter())
        .find(|f| f.key() == key)
        .copied()
}

/// Reads and checks the parameters of `family`'s method in `dict`. A key that is a parameter of
/// another method of the family (left from switching `type`, as OpenFOAM users keep the
/// coefficients of the models they do not use) is not read: it adds a warning to `warnings`.
/// Any other unknown key is an error.
pub fn read_params(
    dict: &Dict,
    family: &dyn FamilyInfo,
    warnings: &mut Vec<Warning>,
) -> Result<Params, FoamError> {
    let key = family.key();
    let sub = dict.subdict_opt(key);
    let name = match sub {
        Some(d) => d.word("type")?.to_string(),
        // `kernel cubicSpline;` is shorthand for `kernel { type cubicSpline; }`
        None if dict.contains(key) => dict.word(key)?.to_string(),
        None => family.default_method().to_string(),
    };
    let method: &Method = family.method(&name).ok_or_else(|| {
        let (at, k) = match sub {
            Some(d) => (d, "type"),
            None => (dict, key),
        };
        at.error_at(
            k,
            format!("unknown {key} method '{name}'; valid: {}", family.names()),
        )
    })?;
    let mut given = Vec::new();
    if let Some(d) = sub {
        let mut allowed: Vec<&str> = vec!["type"];
        allowed.extend(method.params.iter().map(|p| p.name));
        let methods = family.methods();
        for e in d.entries() {
            if allowed.contains(&e.key.as_str()) {
                continue;
            }
            let owners: Vec<&str> = methods
                .iter()
                .filter(|m| m.params.iter().any(|p| p.name == e.key))
                .map(|m| m.name)
                .collect();
            if !owners.is_empty() {
                let uses = if method.params.is_empty() {
                    "no parameters".to_string()
                } else {
                    method
                        .params
                        .iter()
                        .map(|p| p.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                warnings.push(Warning::ignored(
                    &e.pos,
                    &e.key,
                    format!(
                        "{key} type {} uses {uses} ({} is a parameter of {})",
                        method.name,
                        e.key,
                        owners.join(", ")
                    ),
                ));
            }
        }
        let mut known = allowed.clone();
        known.extend(
            methods
                .iter()
                .flat_map(|m| m.params.iter().map(|p| p.name))
                .filter(|k| d.contains(k)),
        );
        d.check_keys(&known)?;
        for par in method.params {
            if !d.contains(par.name) {
                continue;
            }
            let v = if par.unit == "bool" {
                if d.boolean(par.name)? {
                    1.0
                } else {
                    0.0
                }
            } else {
                let v = d.scalar(par.name)?;
                if let Some(want) = par.range.check(v) {
                    return Err(d.error_at(
                        par.name,
                        format!(
                            "{key} method '{}': '{}' [{}] must be {want}, found {}",
                            method.name,
                            par.name,
                            par.unit,
                            crate::case::time_name::echo(v)
                        ),
                    ));
                }
                v
            };
            given.push((par.name, v));
        }
    }
    for par in method.params {
        if matches!(par.default, Default::Required) && !given.iter().any(|(n, _)| *n == par.name) {
            return Err(sub.unwrap_or(dict).error_at(
                par.name,
                format!(
                    "{key} method '{}' needs '{}' [{}]: {}",
                    method.name, par.name, par.unit, par.doc
                ),
            ));
        }
    }
    Ok(Params::new(method, &given))
}

/// Reads `family`'s method from `dict` and builds its parameter type with context `ctx`; keys
/// the method does not read add to `warnings` (see [`read_params`]).
pub fn select<T, C>(
    dict: &Dict,
    family: &Family<T, C>,
    ctx: &C,
    warnings: &mut Vec<Warning>,
) -> Result<T, FoamError> {
    let params = read_params(dict, family, warnings)?;
    let entry = family
        .entry(params.method)
        .expect("read_params returns a registered name");
    (entry.build)(&params, ctx).map_err(|e| {
        let at = dict.subdict_opt(family.key).unwrap_or(dict);
        let key = if at.contains(e.key) {
            e.key
        } else {
            family.key
        };
        at.error_at(
            key,
            format!("{} method '{}': {}", family.key, params.method, e.message),
        )
    })
}
