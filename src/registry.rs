//! The one registry of selectable methods.
//!
//! Every family of methods in `system/sphDict` (and `system/surfaceDict`) is a sub-dictionary
//! whose `type` names the method; the other keys are that method's parameters. A method lives in
//! one file, named after its paper, which declares an [`Entry`]: its stable name, summary,
//! citation, parameters (unit, default, range) and the function that builds the solver's own
//! parameter type from the values read. The family's module registers it with one line in its
//! [`Family`] table. Nothing here knows about dictionaries: the case layer
//! (`case::methods::select`) reads a [`Params`] from a dictionary, checks names, keys and ranges
//! with file:line:col, and calls the entry's builder, so a name maps to exactly one method and
//! there is no catch-all.
//!
//! `sph-solve --list-methods` prints the tables ([`markdown`]), and a test checks that
//! `docs/case-format.md` documents every entry.

/// How a parameter gets its value when the case does not set it.
#[derive(Debug, Clone, Copy)]
pub enum Default {
    /// A fixed value in the parameter's unit.
    Value(f64),
    /// Derived from the rest of the case; the text says how.
    Derived(&'static str),
    /// The case must give it.
    Required,
}

/// The values a parameter accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Any finite number (or yes/no for a `bool`).
    Any,
    /// `> 0`
    Positive,
    /// `≥ 0`
    NonNegative,
    /// `lo ≤ v ≤ hi`
    Closed(f64, f64),
    /// `lo < v ≤ hi`
    OpenClosed(f64, f64),
    /// An integer `≥ 1`
    Count,
}

impl Range {
    /// `None` when `v` is accepted, else what was expected.
    pub fn check(self, v: f64) -> Option<String> {
        let ok = v.is_finite()
            && match self {
                Range::Any => true,
                Range::Positive => v > 0.0,
                Range::NonNegative => v >= 0.0,
                Range::Closed(lo, hi) => (lo..=hi).contains(&v),
                Range::OpenClosed(lo, hi) => v > lo && v <= hi,
                Range::Count => v >= 1.0 && v.fract() == 0.0 && v <= 1e6,
            };
        (!ok).then(|| self.describe())
    }
    /// The accepted values, in words.
    pub fn describe(self) -> String {
        match self {
            Range::Any => "a finite number".into(),
            Range::Positive => "a positive number".into(),
            Range::NonNegative => "a number ≥ 0".into(),
            Range::Closed(lo, hi) => format!("a number in [{lo}, {hi}]"),
            Range::OpenClosed(lo, hi) => format!("a number in ({lo}, {hi}]"),
            Range::Count => "a whole number ≥ 1".into(),
        }
    }
}

/// A declared parameter of a method.
#[derive(Debug, Clone, Copy)]
pub struct Param {
    /// Key in the method's sub-dictionary.
    pub name: &'static str,
    /// SI unit, `-` for dimensionless, `bool` for yes/no.
    pub unit: &'static str,
    /// What the parameter is when the case does not set it.
    pub default: Default,
    /// Accepted values.
    pub range: Range,
    /// One line of meaning.
    pub doc: &'static str,
}

/// Declares a parameter (for the `params` tables of the method files).
pub const fn param(
    name: &'static str,
    unit: &'static str,
    default: Default,
    range: Range,
    doc: &'static str,
) -> Param {
    Param {
        name,
        unit,
        default,
        range,
        doc,
    }
}

/// What a selectable method is: everything the docs and the reader need.
#[derive(Debug, Clone, Copy)]
pub struct Method {
    /// Stable name used as `type` in the dictionary.
    pub name: &'static str,
    /// What it does, in a line.
    pub summary: &'static str,
    /// Paper it implements (authors, year, equations) or `-`.
    pub citation: &'static str,
    /// Its parameters.
    pub params: &'static [Param],
}

/// A parameter value the builder rejects (the case layer adds file:line:col).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// The parameter's key.
    pub key: &'static str,
    /// What is wrong and what was expected.
    pub message: String,
}

/// Builds the solver's own parameter type `T` from the values read and the context `C`
/// (quantities of the rest of the case that derived defaults use).
pub type Build<T, C> = fn(&Params, &C) -> Result<T, ParamError>;

/// A method and its builder: what a method file declares and its family registers.
pub struct Entry<T: 'static, C: 'static> {
    /// The method.
    pub method: Method,
    /// Its builder.
    pub build: Build<T, C>,
}

/// A family of interchangeable methods producing a `T`: one sub-dictionary of `system/sphDict`.
pub struct Family<T: 'static, C: 'static> {
    /// Dictionary key of the family's sub-dictionary.
    pub key: &'static str,
    /// Method used when the sub-dictionary is absent.
    pub default: &'static str,
    /// The methods; `none` is listed where switching the term off makes sense.
    pub entries: &'static [Entry<T, C>],
}

impl<T, C> Family<T, C> {
    /// The entry of this name.
    pub fn entry(&self, name: &str) -> Option<&Entry<T, C>> {
        self.entries.iter().find(|e| e.method.name == name)
    }
}

/// The type-erased view of a family, for listings and documentation checks.
pub trait FamilyInfo: Sync {
    /// Dictionary key.
    fn key(&self) -> &'static str;
    /// Default method name.
    fn default_method(&self) -> &'static str;
    /// The methods in registry order.
    fn methods(&self) -> Vec<&Method>;
    /// The method of this name.
    fn method(&self, name: &str) -> Option<&Method> {
        self.methods().into_iter().find(|m| m.name == name)
    }
    /// Valid names, for error messages.
    fn names(&self) -> String {
        self.methods()
            .iter()
            .map(|m| m.name)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl<T, C> FamilyInfo for Family<T, C> {
    fn key(&self) -> &'static str {
        self.key
    }
    fn default_method(&self) -> &'static str {
        self.default
    }
    fn methods(&self) -> Vec<&Method> {
        self.entries.iter().map(|e| &e.method).collect()
    }
}

/// The values of one method's parameters as read from a case.
#[derive(Debug, Clone)]
pub struct Params {
    /// Method name.
    pub method: &'static str,
    values: Vec<(&'static str, Option<f64>)>,
}

impl Params {
    /// Values for `method`: those given in `given`, else the fixed defaults, else `None`
    /// (derived). The caller has checked required parameters and ranges.
    pub fn new(method: &Method, given: &[(&str, f64)]) -> Self {
        let values = method
            .params
            .iter()
            .map(|p| {
                let g = given.iter().find(|(n, _)| *n == p.name).map(|(_, v)| *v);
                let v = match (g, p.default) {
                    (Some(v), _) => Some(v),
                    (None, Default::Value(v)) => Some(v),
                    _ => None,
                };
                (p.name, v)
            })
            .collect();
        Self {
            method: method.name,
            values,
        }
    }
    /// The value given in the case or the fixed default; `None` for a derived default.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values
            .iter()
            .find(|(n, _)| *n == name)
            .and_then(|(_, v)| *v)
    }
    /// The value, or `derived` when the case did not give it.
    pub fn get_or(&self, name: &str, derived: f64) -> f64 {
        self.get(name).unwrap_or(derived)
    }
    /// A yes/no parameter.
    pub fn flag(&self, name: &str) -> bool {
        self.get(name).is_some_and(|v| v != 0.0)
    }
}

/// The registry as Markdown tables (for `--list-methods` and the docs).
pub fn markdown(families: &[&dyn FamilyInfo]) -> String {
    let esc = |t: &str| t.replace('|', "\\|");
    let mut s = String::new();
    for f in families {
        s.push_str(&format!(
            "\n### `{}` (default `{}`)\n\n| type | what | citation |\n|---|---|---|\n",
            f.key(),
            f.default_method()
        ));
        let methods = f.methods();
        for m in &methods {
            s.push_str(&format!(
                "| `{}` | {} | {} |\n",
                m.name,
                esc(m.summary),
                esc(m.citation)
            ));
        }
        let with_params: Vec<_> = methods.iter().filter(|m| !m.params.is_empty()).collect();
        if with_params.is_empty() {
            continue;
        }
        s.push_str(
            "\n| type | parameter | unit | default | range | meaning |\n|---|---|---|---|---|---|\n",
        );
        for m in with_params {
            for par in m.params {
                s.push_str(&format!(
                    "| `{}` | `{}` | {} | {} | {} | {} |\n",
                    m.name,
                    par.name,
                    par.unit,
                    esc(&default_text(par)),
                    if par.unit == "bool" {
                        "yes/no".into()
                    } else {
                        par.range.describe()
                    },
                    esc(par.doc)
                ));
            }
        }
    }
    s
}

/// A parameter's default as the docs write it.
pub fn default_text(par: &Param) -> String {
    match par.default {
        Default::Value(v) if par.unit == "bool" => {
            if v != 0.0 {
                "yes".into()
            } else {
                "no".into()
            }
        }
        Default::Value(v) => format!("{v}"),
        Default::Derived(d) => d.into(),
        Default::Required => "required".into(),
    }
}
