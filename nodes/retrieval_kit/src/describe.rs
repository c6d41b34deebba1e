//! Parameter descriptors: what `ros2 param describe` shows.
//!
//! The description of a parameter is the comment above it in the node's
//! shipped `config/<node>.yaml` (the one place every parameter is documented);
//! its numeric range comes from the bounds the node's parameter struct
//! declares ([`crate::params::NodeParams::bounds`]), the same bounds that
//! refuse a set with the parameter's name and the bound it broke.

use std::collections::BTreeMap;

/// A bound on one parameter's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// A finite number `>= min`.
    AtLeast(f64),
    /// A finite number `> 0`.
    Positive,
    /// A finite number in `[min, max]`.
    Range(f64, f64),
    /// An integer `>= min`.
    IntAtLeast(i64),
    /// An integer in `[min, max]`.
    IntRange(i64, i64),
    /// One of these integers.
    IntOneOf(&'static [i64]),
    /// One of these strings.
    OneOf(&'static [&'static str]),
}

impl Bound {
    /// Checks `value` (a double or an integer parameter's value, or a string).
    pub fn check(&self, name: &str, value: &ros2_client::ParameterValue) -> Result<(), String> {
        use ros2_client::ParameterValue as V;
        let ok = match (self, value) {
            (Bound::AtLeast(min), V::Double(v)) => v.is_finite() && v >= min,
            (Bound::Positive, V::Double(v)) => v.is_finite() && *v > 0.0,
            (Bound::Range(lo, hi), V::Double(v)) => v.is_finite() && v >= lo && v <= hi,
            (Bound::IntAtLeast(min), V::Integer(v)) => v >= min,
            (Bound::IntRange(lo, hi), V::Integer(v)) => v >= lo && v <= hi,
            (Bound::IntOneOf(set), V::Integer(v)) => set.contains(v),
            (Bound::OneOf(set), V::String(s)) => set.contains(&s.as_str()),
            _ => true,
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "parameter {name} = {} must be {}",
                crate::params::show(value),
                self.describe()
            ))
        }
    }

    /// The bound in words (`>= 0`, `in [0, 1]`, `one of 1, 2, 4`).
    pub fn describe(&self) -> String {
        let list = |v: Vec<String>| v.join(", ");
        match self {
            Bound::AtLeast(m) => format!(">= {m}"),
            Bound::Positive => "> 0".to_string(),
            Bound::Range(lo, hi) => format!("in [{lo}, {hi}]"),
            Bound::IntAtLeast(m) => format!(">= {m}"),
            Bound::IntRange(lo, hi) => format!("in [{lo}, {hi}]"),
            Bound::IntOneOf(s) => {
                format!("one of {}", list(s.iter().map(i64::to_string).collect()))
            }
            Bound::OneOf(s) => format!(
                "one of {}",
                list(s.iter().map(|x| format!("{x:?}")).collect())
            ),
        }
    }

    /// The ROS descriptor's range and additional constraints for this bound.
    pub fn range(&self) -> (ros2_client::parameters::NumericRange, String) {
        use ros2_client::parameters::NumericRange as R;
        let fp = |from_value, to_value| R::FloatingPointRange {
            from_value,
            to_value,
            step: 0.0,
        };
        let int = |from_value, to_value| R::IntegerRange {
            from_value,
            to_value,
            step: 0,
        };
        match *self {
            Bound::AtLeast(m) => (fp(m, f64::MAX), String::new()),
            // ROS ranges are closed: "> 0" is said in words.
            Bound::Positive => (R::NotSpecified, "finite and > 0".to_string()),
            Bound::Range(lo, hi) => (fp(lo, hi), String::new()),
            Bound::IntAtLeast(m) => (int(m, i64::MAX), String::new()),
            Bound::IntRange(lo, hi) => (int(lo, hi), String::new()),
            Bound::IntOneOf(_) | Bound::OneOf(_) => (R::NotSpecified, self.describe()),
        }
    }
}

/// The comment above each parameter of `node` in a `ros__parameters` YAML
/// file, by dotted name (`hand.finger_length`); comment lines are joined with
/// spaces. Parameters without a comment are absent.
pub fn descriptions_from_yaml(text: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut comment: Vec<String> = Vec::new();
    // (indent, key) of the enclosing mappings below `ros__parameters`.
    let mut stack: Vec<(usize, String)> = Vec::new();
    let mut params_indent: Option<usize> = None;
    for line in text.lines() {
        let trimmed = line.trim_start();
        let indent = line.len() - trimmed.len();
        if trimmed.is_empty() {
            comment.clear();
            continue;
        }
        if let Some(c) = trimmed.strip_prefix('#') {
            comment.push(c.trim().to_string());
            continue;
        }
        let Some((key, rest)) = trimmed.split_once(':') else {
            comment.clear();
            continue;
        };
        let key = key.trim().trim_matches('"').to_string();
        if key == "ros__parameters" {
            params_indent = Some(indent);
            stack.clear();
            comment.clear();
            continue;
        }
        let Some(base) = params_indent else {
            comment.clear();
            continue;
        };
        if indent <= base {
            params_indent = None;
            stack.clear();
            comment.clear();
            continue;
        }
        while stack.last().is_some_and(|(i, _)| *i >= indent) {
            stack.pop();
        }
        let dotted = stack
            .iter()
            .map(|(_, k)| k.as_str())
            .chain([key.as_str()])
            .collect::<Vec<_>>()
            .join(".");
        if !comment.is_empty() {
            out.insert(dotted, comment.join(" "));
        }
        comment.clear();
        // A key with nothing after the colon opens a nested mapping.
        let value = rest.split('#').next().unwrap_or("").trim();
        if value.is_empty() {
            stack.push((indent, key));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_client::ParameterValue as V;

    #[test]
    fn comments_become_descriptions() {
        let text = "# file header\nnode:\n  ros__parameters:\n    # Rate of frames,\n    # per second.\n    rate: 60.0\n    count: 3\n    # The hand.\n    hand:\n      # Finger length, metres.\n      finger_length: 0.09 # trailing\n    # After the hand.\n    name: \"a\"\n";
        let d = descriptions_from_yaml(text);
        assert_eq!(d["rate"], "Rate of frames, per second.");
        assert!(!d.contains_key("count"));
        assert_eq!(d["hand"], "The hand.");
        assert_eq!(d["hand.finger_length"], "Finger length, metres.");
        assert_eq!(d["name"], "After the hand.");
        assert!(!d.contains_key("node"));
    }

    #[test]
    fn bounds_name_the_parameter_and_the_bound() {
        assert!(Bound::Range(0.0, 1.0).check("q", &V::Double(0.5)).is_ok());
        let e = Bound::Range(0.0, 1.0)
            .check("q", &V::Double(1.5))
            .expect_err("out of range");
        assert_eq!(e, "parameter q = 1.5 must be in [0, 1]");
        assert!(Bound::Positive.check("r", &V::Double(0.0)).is_err());
        assert!(Bound::Positive.check("r", &V::Double(f64::NAN)).is_err());
        assert!(
            Bound::IntOneOf(&[1, 2, 4])
                .check("n", &V::Integer(3))
                .expect_err("not one of them")
                .ends_with("one of 1, 2, 4")
        );
        assert!(
            Bound::OneOf(&["paper", "random"])
                .check("o", &V::String("x".into()))
                .is_err()
        );
    }
}
