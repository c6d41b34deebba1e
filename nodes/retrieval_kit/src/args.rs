//! The ROS 2 command line, as `rcl` parses it, for nodes started without a
//! ROS install: `node [own args] --ros-args [-p name:=value] [--params-file F]
//! [-r from:=to] [-r __node:=name] [-r __ns:=/ns] [--log-level L] [--]`.

use thiserror::Error;

/// What the ROS section of a command line asks for.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// `-p name:=value`, in order; values are YAML scalars or sequences.
    pub params: Vec<(String, String)>,
    /// `--params-file path`, in order.
    pub params_files: Vec<String>,
    /// `-r from:=to` topic/service remaps.
    pub remaps: Vec<(String, String)>,
    /// `-r __node:=name`.
    pub node_name: Option<String>,
    /// `-r __ns:=/namespace`.
    pub namespace: Option<String>,
    /// `--log-level level`.
    pub log_level: Option<String>,
    /// Arguments outside `--ros-args ... --`.
    pub other: Vec<String>,
}

/// A malformed ROS command line.
#[derive(Debug, Error, PartialEq)]
pub enum ArgsError {
    /// A flag without its value.
    #[error("{flag} needs a value")]
    MissingValue {
        /// The flag.
        flag: String,
    },
    /// A `name:=value` pair without `:=`.
    #[error("expected name:=value after {flag}, got {got:?}")]
    NotAssignment {
        /// The flag.
        flag: String,
        /// What was given.
        got: String,
    },
    /// An unknown flag inside `--ros-args`.
    #[error("unknown ROS argument {0:?}")]
    Unknown(String),
}

fn assignment(flag: &str, s: &str) -> Result<(String, String), ArgsError> {
    s.split_once(":=")
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .filter(|(a, _)| !a.is_empty())
        .ok_or_else(|| ArgsError::NotAssignment {
            flag: flag.to_string(),
            got: s.to_string(),
        })
}

/// Parses a command line (without the program name).
pub fn parse<I: IntoIterator<Item = String>>(args: I) -> Result<RosArgs, ArgsError> {
    let mut out = RosArgs::default();
    let mut it = args.into_iter();
    let mut in_ros = false;
    while let Some(a) = it.next() {
        if !in_ros {
            if a == "--ros-args" {
                in_ros = true;
            } else {
                out.other.push(a);
            }
            continue;
        }
        let mut value = |flag: &str| {
            it.next().ok_or_else(|| ArgsError::MissingValue {
                flag: flag.to_string(),
            })
        };
        match a.as_str() {
            "--" => in_ros = false,
            "--ros-args" => {}
            "-p" | "--param" => {
                let v = value(&a)?;
                out.params.push(assignment(&a, &v)?);
            }
            "--params-file" => out.params_files.push(value(&a)?),
            "-r" | "--remap" => {
                let v = value(&a)?;
                let (from, to) = assignment(&a, &v)?;
                match from.as_str() {
                    "__node" | "__name" => out.node_name = Some(to),
                    "__ns" => out.namespace = Some(to),
                    _ => out.remaps.push((from, to)),
                }
            }
            "--log-level" => out.log_level = Some(value(&a)?),
            "--enable-rosout-logs"
            | "--disable-rosout-logs"
            | "--enable-stdout-logs"
            | "--disable-stdout-logs"
            | "--enable-external-lib-logs"
            | "--disable-external-lib-logs" => {}
            other => return Err(ArgsError::Unknown(other.to_string())),
        }
    }
    Ok(out)
}

/// Normalises a namespace: leading `/`, no trailing `/` (except the root).
pub fn normalize_namespace(ns: &str) -> String {
    let trimmed = ns.trim_matches('/');
    if trimmed.is_empty() {
        "/".to_string()
    } else {
        format!("/{trimmed}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(s: &[&str]) -> Vec<String> {
        s.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn full_command_line() {
        let a = parse(v(&[
            "--scene",
            "x.yaml",
            "--ros-args",
            "-p",
            "rate:=5",
            "--params-file",
            "c.yaml",
            "-r",
            "scans:=/robot/scans",
            "-r",
            "__node:=gus2",
            "-r",
            "__ns:=/lab",
            "--log-level",
            "debug",
            "--",
            "tail",
        ]))
        .expect("parses");
        assert_eq!(a.params, vec![("rate".into(), "5".into())]);
        assert_eq!(a.params_files, vec!["c.yaml".to_string()]);
        assert_eq!(a.remaps, vec![("scans".into(), "/robot/scans".into())]);
        assert_eq!(a.node_name.as_deref(), Some("gus2"));
        assert_eq!(a.namespace.as_deref(), Some("/lab"));
        assert_eq!(a.log_level.as_deref(), Some("debug"));
        assert_eq!(a.other, v(&["--scene", "x.yaml", "tail"]));
    }

    #[test]
    fn errors_are_reported() {
        assert_eq!(
            parse(v(&["--ros-args", "-p"])),
            Err(ArgsError::MissingValue { flag: "-p".into() })
        );
        assert!(matches!(
            parse(v(&["--ros-args", "-p", "novalue"])),
            Err(ArgsError::NotAssignment { .. })
        ));
        assert!(matches!(
            parse(v(&["--ros-args", "--bogus"])),
            Err(ArgsError::Unknown(_))
        ));
    }

    #[test]
    fn namespaces() {
        assert_eq!(normalize_namespace(""), "/");
        assert_eq!(normalize_namespace("lab/"), "/lab");
        assert_eq!(normalize_namespace("/a/b"), "/a/b");
    }
}
