//! Node parameters: one typed struct per node, loaded the ROS way.
//!
//! Order of precedence (later wins): the struct's `Default` (the paper's
//! values), `config/<node>.yaml`, each `--params-file`, each `-p name:=value`.
//! Files use the standard form
//! ```yaml
//! gus:                 # node name, fully qualified name, or /** for all nodes
//!   ros__parameters:
//!     frame_rate: 60.0
//! ```
//! Nested structs become dotted ROS parameter names (`hand.finger_length`).
//! Every field is declared as a ROS parameter; a set from rclpy is checked
//! against the declared type and the struct's `validate()` before it lands.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Mutex, RwLock};

use ros2_client::ParameterValue;
use serde::Serialize;
use serde::de::DeserializeOwned;
use thiserror::Error;
use yaml_serde::{Mapping, Value};

/// A node's typed parameter struct.
pub trait NodeParams:
    Serialize + DeserializeOwned + Default + Clone + Send + Sync + 'static
{
    /// Rejects values that make no sense together or alone (with the reason).
    fn validate(&self) -> Result<(), String> {
        Ok(())
    }

    /// Bounds of single parameters, by dotted name: checked before
    /// [`Self::validate`] on every load and set (a refusal names the
    /// parameter and the bound it broke) and announced as the parameter's
    /// range in its descriptor.
    fn bounds() -> Vec<(&'static str, crate::describe::Bound)> {
        Vec::new()
    }

    /// Whether the node reads parameter `name` only once, at its start: such
    /// a parameter is announced read-only and a set of it is refused.
    fn read_only(_name: &str) -> bool {
        false
    }
}

/// A parameter value as a user would write it (`0.5`, `3`, `"paper"`).
pub(crate) fn show(value: &ParameterValue) -> String {
    match value {
        ParameterValue::Double(d) => format!("{d}"),
        ParameterValue::Integer(i) => format!("{i}"),
        ParameterValue::String(s) => format!("{s:?}"),
        ParameterValue::Boolean(b) => format!("{b}"),
        other => format!("{other:?}"),
    }
}

/// Why parameters could not be loaded.
#[derive(Debug, Error)]
pub enum ParamError {
    /// A parameter file could not be read.
    #[error("cannot read parameter file {path}: {reason}")]
    File {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A parameter name the node does not have.
    #[error("unknown parameter {name:?} (from {source_desc}); known: {known}")]
    Unknown {
        /// The name.
        name: String,
        /// Where it came from.
        source_desc: String,
        /// The known names.
        known: String,
    },
    /// A value of the wrong type or out of range.
    #[error("invalid parameters: {0}")]
    Invalid(String),
}

/// Flattens a YAML mapping into dotted keys.
pub fn flatten(prefix: &str, value: &Value, out: &mut BTreeMap<String, Value>) {
    match value {
        Value::Mapping(m) => {
            for (k, v) in m {
                let key = match k {
                    Value::String(s) => s.clone(),
                    other => yaml_serde::to_string(other)
                        .unwrap_or_default()
                        .trim()
                        .to_string(),
                };
                let full = if prefix.is_empty() {
                    key
                } else {
                    format!("{prefix}.{key}")
                };
                flatten(&full, v, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.clone());
        }
    }
}

/// Rebuilds a nested mapping from dotted keys.
pub fn unflatten(flat: &BTreeMap<String, Value>) -> Value {
    let mut root = Mapping::new();
    for (k, v) in flat {
        let mut node = &mut root;
        let parts: Vec<&str> = k.split('.').collect();
        for (i, p) in parts.iter().enumerate() {
            let key = Value::String((*p).to_string());
            if i + 1 == parts.len() {
                node.insert(key, v.clone());
            } else {
                let entry = node
                    .entry(key)
                    .or_insert_with(|| Value::Mapping(Mapping::new()));
                if !entry.is_mapping() {
                    *entry = Value::Mapping(Mapping::new());
                }
                node = match entry {
                    Value::Mapping(m) => m,
                    _ => unreachable!("just made a mapping"),
                };
            }
        }
    }
    Value::Mapping(root)
}

/// A YAML value as a ROS parameter value, typed like `like` (the default):
/// an integer given for a double parameter becomes a double.
pub fn to_parameter(value: &Value, like: Option<&Value>) -> Result<ParameterValue, String> {
    let wants_float = matches!(like, Some(Value::Number(n)) if n.is_f64());
    Ok(match value {
        Value::Bool(b) => ParameterValue::Boolean(*b),
        Value::Number(n) if n.is_f64() || wants_float => {
            ParameterValue::Double(n.as_f64().unwrap_or(f64::NAN))
        }
        Value::Number(n) => ParameterValue::Integer(
            n.as_i64()
                .ok_or_else(|| format!("{n} does not fit in int64"))?,
        ),
        Value::String(s) => ParameterValue::String(s.clone()),
        Value::Null => ParameterValue::NotSet,
        Value::Sequence(seq) => {
            let like_float = matches!(like, Some(Value::Sequence(s)) if s.first().is_some_and(|x| x.as_f64().is_some() && x.as_i64().is_none()));
            if seq.iter().all(Value::is_bool) {
                ParameterValue::BooleanArray(seq.iter().filter_map(Value::as_bool).collect())
            } else if seq.iter().all(|v| v.as_i64().is_some()) && !like_float {
                ParameterValue::IntegerArray(seq.iter().filter_map(Value::as_i64).collect())
            } else if seq.iter().all(|v| v.as_f64().is_some()) {
                ParameterValue::DoubleArray(seq.iter().filter_map(Value::as_f64).collect())
            } else if seq.iter().all(Value::is_string) {
                ParameterValue::StringArray(
                    seq.iter()
                        .filter_map(|v| v.as_str().map(str::to_string))
                        .collect(),
                )
            } else {
                return Err("a list must hold values of one type".into());
            }
        }
        other => return Err(format!("unsupported parameter value {other:?}")),
    })
}

/// A ROS parameter value as YAML.
pub fn from_parameter(value: &ParameterValue) -> Value {
    match value {
        ParameterValue::NotSet => Value::Null,
        ParameterValue::Boolean(b) => Value::Bool(*b),
        ParameterValue::Integer(i) => Value::Number((*i).into()),
        ParameterValue::Double(d) => Value::Number((*d).into()),
        ParameterValue::String(s) => Value::String(s.clone()),
        ParameterValue::ByteArray(b) => Value::Sequence(
            b.iter()
                .map(|x| Value::Number(u64::from(*x).into()))
                .collect(),
        ),
        ParameterValue::BooleanArray(b) => {
            Value::Sequence(b.iter().map(|x| Value::Bool(*x)).collect())
        }
        ParameterValue::IntegerArray(a) => {
            Value::Sequence(a.iter().map(|x| Value::Number((*x).into())).collect())
        }
        ParameterValue::DoubleArray(a) => {
            Value::Sequence(a.iter().map(|x| Value::Number((*x).into())).collect())
        }
        ParameterValue::StringArray(a) => {
            Value::Sequence(a.iter().map(|x| Value::String(x.clone())).collect())
        }
    }
}

fn same_kind(a: &ParameterValue, b: &ParameterValue) -> bool {
    std::mem::discriminant(a) == std::mem::discriminant(b)
}

fn kind_name(v: &ParameterValue) -> &'static str {
    match v {
        ParameterValue::NotSet => "not set",
        ParameterValue::Boolean(_) => "bool",
        ParameterValue::Integer(_) => "integer",
        ParameterValue::Double(_) => "double",
        ParameterValue::String(_) => "string",
        ParameterValue::ByteArray(_) => "byte array",
        ParameterValue::BooleanArray(_) => "bool array",
        ParameterValue::IntegerArray(_) => "integer array",
        ParameterValue::DoubleArray(_) => "double array",
        ParameterValue::StringArray(_) => "string array",
    }
}

fn typed<P: NodeParams>(
    flat: &BTreeMap<String, Value>,
    defaults: &BTreeMap<String, Value>,
) -> Result<P, String> {
    for (name, bound) in P::bounds() {
        if let Some(v) = flat.get(name) {
            bound.check(name, &to_parameter(v, defaults.get(name))?)?;
        }
    }
    let p: P = yaml_serde::from_value(unflatten(flat)).map_err(|e| e.to_string())?;
    p.validate()?;
    Ok(p)
}

/// `value` (a parameter struct) as dotted keys.
fn flat_of<T: Serialize>(value: &T) -> Result<BTreeMap<String, Value>, String> {
    let mut flat = BTreeMap::new();
    flatten(
        "",
        &yaml_serde::to_value(value).map_err(|e| e.to_string())?,
        &mut flat,
    );
    Ok(flat)
}

/// Every check a node's parameters get: the declared bounds
/// ([`NodeParams::bounds`]), then [`NodeParams::validate`].
pub fn check_all<P: NodeParams>(p: &P) -> Result<(), String> {
    typed::<P>(&flat_of(p)?, &flat_of(&P::default())?).map(|_| ())
}

/// Picks the `ros__parameters` of `node` from a parsed parameter file.
fn section_for<'a>(doc: &'a Value, base_name: &str, fq_name: &str) -> Vec<&'a Value> {
    let Value::Mapping(m) = doc else {
        return Vec::new();
    };
    let mut out = Vec::new();
    // Wildcards first so that a node's own section wins.
    for key in
        ["/**", "**"]
            .iter()
            .copied()
            .chain([base_name, fq_name, fq_name.trim_start_matches('/')])
    {
        if let Some(section) = m.get(Value::String(key.to_string()))
            && let Some(p) = section.get("ros__parameters")
            && !out.iter().any(|x: &&Value| std::ptr::eq(*x, p))
        {
            out.push(p);
        }
    }
    out
}

/// The node's parameters: the typed struct and the flat ROS view, kept in step.
#[derive(Debug)]
pub struct ParamStore<P> {
    typed: Arc<RwLock<P>>,
    flat: Arc<Mutex<BTreeMap<String, Value>>>,
    defaults: BTreeMap<String, Value>,
    use_sim_time: Option<bool>,
}

/// The parameter every ROS node has besides its own: follow `/clock`.
pub const USE_SIM_TIME: &str = "use_sim_time";

fn parse_use_sim_time(v: &Value, source: &str) -> Result<bool, ParamError> {
    v.as_bool()
        .or_else(|| v.as_str().and_then(|s| s.parse().ok()))
        .ok_or_else(|| {
            ParamError::Invalid(format!(
                "use_sim_time (from {source}) must be true or false"
            ))
        })
}

impl<P> Clone for ParamStore<P> {
    fn clone(&self) -> Self {
        Self {
            typed: Arc::clone(&self.typed),
            flat: Arc::clone(&self.flat),
            defaults: self.defaults.clone(),
            use_sim_time: self.use_sim_time,
        }
    }
}

impl<P: NodeParams> ParamStore<P> {
    /// Loads defaults, then `files` in order, then `overrides`.
    pub fn load(
        base_name: &str,
        fq_name: &str,
        files: &[&Path],
        overrides: &[(String, String)],
    ) -> Result<Self, ParamError> {
        let defaults = flat_of(&P::default()).map_err(ParamError::Invalid)?;
        let known = || defaults.keys().cloned().collect::<Vec<_>>().join(", ");
        let mut flat = defaults.clone();
        let mut use_sim_time = None;
        for path in files {
            let text = std::fs::read_to_string(path).map_err(|e| ParamError::File {
                path: path.display().to_string(),
                reason: e.to_string(),
            })?;
            let doc: Value = yaml_serde::from_str(&text).map_err(|e| ParamError::File {
                path: path.display().to_string(),
                reason: e.to_string(),
            })?;
            for section in section_for(&doc, base_name, fq_name) {
                let mut entries = BTreeMap::new();
                flatten("", section, &mut entries);
                for (k, v) in entries {
                    if k.is_empty() {
                        continue;
                    }
                    if k == USE_SIM_TIME {
                        use_sim_time = Some(parse_use_sim_time(&v, &path.display().to_string())?);
                        continue;
                    }
                    if !defaults.contains_key(&k) {
                        return Err(ParamError::Unknown {
                            name: k,
                            source_desc: path.display().to_string(),
                            known: known(),
                        });
                    }
                    flat.insert(k, v);
                }
            }
        }
        for (k, raw) in overrides {
            let v: Value = yaml_serde::from_str(raw).unwrap_or_else(|_| Value::String(raw.clone()));
            if k == USE_SIM_TIME {
                use_sim_time = Some(parse_use_sim_time(&v, "-p")?);
                continue;
            }
            if !defaults.contains_key(k) {
                return Err(ParamError::Unknown {
                    name: k.clone(),
                    source_desc: "-p".into(),
                    known: known(),
                });
            }
            flat.insert(k.clone(), v);
        }
        let p = typed::<P>(&flat, &defaults).map_err(ParamError::Invalid)?;
        Ok(Self {
            typed: Arc::new(RwLock::new(p)),
            flat: Arc::new(Mutex::new(flat)),
            defaults,
            use_sim_time,
        })
    }

    /// `use_sim_time` as a parameter file or `-p` gave it (None: not given).
    pub fn use_sim_time(&self) -> Option<bool> {
        self.use_sim_time
    }

    /// The current typed parameters.
    pub fn get(&self) -> P {
        match self.typed.read() {
            Ok(p) => p.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        }
    }

    /// Every parameter as a ROS value, for declaration.
    pub fn declarations(&self) -> Result<Vec<(String, ParameterValue)>, ParamError> {
        let flat = self
            .flat
            .lock()
            .map_err(|_| ParamError::Invalid("parameter lock poisoned".into()))?;
        flat.iter()
            .map(|(k, v)| {
                to_parameter(v, self.defaults.get(k))
                    .map(|p| (k.clone(), p))
                    .map_err(|e| ParamError::Invalid(format!("{k}: {e}")))
            })
            .collect()
    }

    /// The ROS descriptor of every parameter: its description (from
    /// `descriptions`, the comments of the shipped config file), its type, and
    /// the range or constraint of its declared bound.
    pub fn descriptors(
        &self,
        descriptions: &BTreeMap<String, String>,
    ) -> Result<Vec<ros2_client::parameters::ParameterDescriptor>, ParamError> {
        let bounds: BTreeMap<&str, crate::describe::Bound> = P::bounds().into_iter().collect();
        Ok(self
            .declarations()?
            .into_iter()
            .map(|(name, value)| {
                let (range, additional_constraints) = bounds
                    .get(name.as_str())
                    .map(crate::describe::Bound::range)
                    .unwrap_or((
                        ros2_client::parameters::NumericRange::NotSpecified,
                        String::new(),
                    ));
                ros2_client::parameters::ParameterDescriptor {
                    description: descriptions.get(&name).cloned().unwrap_or_default(),
                    param_type: value.to_parameter_type(),
                    additional_constraints,
                    read_only: P::read_only(&name),
                    dynamic_typing: false,
                    range,
                    name,
                }
            })
            .collect())
    }

    /// Checks a runtime set (from the parameter services) without applying it.
    pub fn check(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        let Some(default) = self.defaults.get(name) else {
            return Err(format!("unknown parameter {name:?}"));
        };
        let declared = to_parameter(default, Some(default))?;
        if !same_kind(&declared, value) {
            return Err(format!(
                "parameter {name} is of type {}, not {}",
                kind_name(&declared),
                kind_name(value)
            ));
        }
        let mut flat = self
            .flat
            .lock()
            .map_err(|_| "parameter lock poisoned".to_string())?
            .clone();
        flat.insert(name.to_string(), from_parameter(value));
        typed::<P>(&flat, &self.defaults).map(|_| ())
    }

    /// Applies a runtime set that [`Self::check`] accepted.
    pub fn apply(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        let mut flat = self
            .flat
            .lock()
            .map_err(|_| "parameter lock poisoned".to_string())?;
        let mut candidate = flat.clone();
        candidate.insert(name.to_string(), from_parameter(value));
        let p = typed::<P>(&candidate, &self.defaults)?;
        *flat = candidate;
        match self.typed.write() {
            Ok(mut t) => *t = p,
            Err(poisoned) => *poisoned.into_inner() = p,
        }
        Ok(())
    }
}

/// Checks that a shipped parameter file loads for `node` and states exactly
/// the struct's defaults (the test every node crate runs on its
/// `config/<node>.yaml`).
pub fn check_shipped_config<P: NodeParams + PartialEq + std::fmt::Debug>(
    node: &str,
    file: &Path,
) -> Result<(), String> {
    let store = ParamStore::<P>::load(node, &format!("/{node}"), &[file], &[])
        .map_err(|e| e.to_string())?;
    let loaded = store.get();
    if loaded == P::default() {
        Ok(())
    } else {
        Err(format!(
            "{} states {loaded:?}, the defaults are {:?}",
            file.display(),
            P::default()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::{Deserialize, Serialize};

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Hand {
        finger_length: f64,
    }
    impl Default for Hand {
        fn default() -> Self {
            Self { finger_length: 0.1 }
        }
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct P {
        rate: f64,
        count: i64,
        name: String,
        hand: Hand,
    }
    impl Default for P {
        fn default() -> Self {
            Self {
                rate: 60.0,
                count: 3,
                name: "a".into(),
                hand: Hand::default(),
            }
        }
    }
    impl NodeParams for P {
        fn validate(&self) -> Result<(), String> {
            if self.rate > 0.0 {
                Ok(())
            } else {
                Err(format!("rate must be > 0, got {}", self.rate))
            }
        }
    }

    fn write(text: &str) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("kit-params-{}-{}", std::process::id(), text.len()));
        std::fs::create_dir_all(&dir).expect("dir");
        let f = dir.join("p.yaml");
        std::fs::write(&f, text).expect("write");
        f
    }

    #[test]
    fn precedence_file_then_override() {
        let f = write(
            "/**:\n  ros__parameters:\n    count: 9\nnode:\n  ros__parameters:\n    rate: 30\n    hand:\n      finger_length: 0.2\n",
        );
        let s = ParamStore::<P>::load("node", "/node", &[&f], &[("name".into(), "zz".into())])
            .expect("load");
        let p = s.get();
        assert_eq!(p.rate, 30.0);
        assert_eq!(p.count, 9);
        assert_eq!(p.name, "zz");
        assert_eq!(p.hand.finger_length, 0.2);
        let decl = s.declarations().expect("decl");
        assert!(decl.contains(&("rate".into(), ParameterValue::Double(30.0))));
        assert!(decl.contains(&("hand.finger_length".into(), ParameterValue::Double(0.2))));
        assert!(decl.contains(&("count".into(), ParameterValue::Integer(9))));
    }

    #[test]
    fn unknown_and_invalid_are_rejected() {
        let f = write("node:\n  ros__parameters:\n    bogus: 1\n");
        assert!(matches!(
            ParamStore::<P>::load("node", "/node", &[&f], &[]),
            Err(ParamError::Unknown { .. })
        ));
        let e = ParamStore::<P>::load("node", "/node", &[], &[("rate".into(), "-1".into())]);
        assert!(matches!(e, Err(ParamError::Invalid(m)) if m.contains("rate must be > 0")));
        let e = ParamStore::<P>::load("node", "/node", &[], &[("count".into(), "many".into())]);
        assert!(matches!(e, Err(ParamError::Invalid(_))));
    }

    #[test]
    fn runtime_sets_are_checked() {
        let s = ParamStore::<P>::load("node", "/node", &[], &[]).expect("load");
        assert!(s.check("rate", &ParameterValue::Double(10.0)).is_ok());
        assert!(s.check("rate", &ParameterValue::Double(-1.0)).is_err());
        assert!(
            s.check("rate", &ParameterValue::String("x".into()))
                .err()
                .unwrap_or_default()
                .contains("type double")
        );
        assert!(s.check("nope", &ParameterValue::Integer(1)).is_err());
        s.apply("hand.finger_length", &ParameterValue::Double(0.3))
            .expect("apply");
        assert_eq!(s.get().hand.finger_length, 0.3);
    }
}
