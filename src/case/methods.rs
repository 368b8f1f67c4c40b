//! Reading a method choice from a dictionary: `family { type NAME; params; }`, the shorthand
//! `family NAME;`, or the family default when absent. Names, keys, required parameters and
//! ranges are checked against the method's declaration in [`crate::registry`], with
//! file:line:col; the method's own builder then makes the solver's parameter type.

use super::foam::{Dict, FoamError};
use crate::registry::{Default, Family, FamilyInfo, Method, Params};

/// Reads and checks the parameters of `family`'s method in `dict`.
pub fn read_params(dict: &Dict, family: &dyn FamilyInfo) -> Result<Params, FoamError> {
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
        d.check_keys(&allowed)?;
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
                            "{key} method '{}': '{}' [{}] must be {want}, found {v}",
                            method.name, par.name, par.unit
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

/// Reads `family`'s method from `dict` and builds its parameter type with context `ctx`.
pub fn select<T, C>(dict: &Dict, family: &Family<T, C>, ctx: &C) -> Result<T, FoamError> {
    let params = read_params(dict, family)?;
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
