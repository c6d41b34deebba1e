//! Generates the Rust mirror of this package from its interface files.
//!
//! Every `msg/*.msg`, `srv/*.srv` and `action/*.action` becomes one
//! `ros_message!` invocation per part, with fields in file order, the ROS type
//! in rosidl's Python spelling (for the drift tests), and the constants.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

const PACKAGE: &str = "retrieval_msgs";

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("manifest dir"));
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("out dir"));
    println!("cargo:rerun-if-changed=msg");
    println!("cargo:rerun-if-changed=srv");
    println!("cargo:rerun-if-changed=action");

    let mut registry = Vec::new();
    let mut msg_rs = String::new();
    for (name, text) in read_dir(&root.join("msg"), "msg") {
        let def = parse_block(&name, &text).unwrap_or_else(|e| panic!("msg/{name}.msg: {e}"));
        emit_struct(&mut msg_rs, &name, &format!("{PACKAGE}/msg/{name}"), &def);
        registry.push((format!("msg::{name}"), name.clone(), true));
    }
    let mut srv_rs = String::new();
    for (name, text) in read_dir(&root.join("srv"), "srv") {
        let parts = split_parts(&text);
        assert!(
            parts.len() == 2,
            "srv/{name}.srv: expected 2 parts separated by ---, got {}",
            parts.len()
        );
        for (suffix, part) in ["Request", "Response"].iter().zip(&parts) {
            let def = parse_block(&name, part).unwrap_or_else(|e| panic!("srv/{name}.srv: {e}"));
            let rust = format!("{name}{suffix}");
            emit_struct(
                &mut srv_rs,
                &rust,
                &format!("{PACKAGE}/srv/{name}_{suffix}"),
                &def,
            );
            registry.push((format!("srv::{rust}"), rust, false));
        }
        let _ = writeln!(
            srv_rs,
            "crate::ros_service!(\"{PACKAGE}\", {name}, {name}Request, {name}Response);\n"
        );
    }
    let mut action_rs = String::new();
    for (name, text) in read_dir(&root.join("action"), "action") {
        let parts = split_parts(&text);
        assert!(
            parts.len() == 3,
            "action/{name}.action: expected 3 parts separated by ---, got {}",
            parts.len()
        );
        for (suffix, part) in ["Goal", "Result", "Feedback"].iter().zip(&parts) {
            let def =
                parse_block(&name, part).unwrap_or_else(|e| panic!("action/{name}.action: {e}"));
            let rust = format!("{name}{suffix}");
            emit_struct(
                &mut action_rs,
                &rust,
                &format!("{PACKAGE}/action/{name}_{suffix}"),
                &def,
            );
            registry.push((format!("action::{rust}"), rust, false));
        }
        let _ = writeln!(
            action_rs,
            "crate::ros_action!(\"{PACKAGE}\", {name}, {name}Goal, {name}Result, {name}Feedback);\n"
        );
    }

    let mut reg = String::from(
        "/// Schemas of every type generated from this package's interface files.\n\
         pub fn package_schemas() -> Vec<TypeSchema> {\n    vec![\n",
    );
    for (path, _, _) in &registry {
        let _ = writeln!(reg, "        schema_of::<{path}>(),");
    }
    reg.push_str("    ]\n}\n\n");
    reg.push_str(
        "/// Calls `$m!(Type, \"Name\")` for every message type of `msg/` (not the\n\
         /// service and action parts), e.g. to create a publisher per type.\n\
         #[macro_export]\nmacro_rules! for_each_package_message {\n    ($m:ident) => {\n",
    );
    for (path, name, is_msg) in &registry {
        if *is_msg {
            let _ = writeln!(reg, "        $m!($crate::{path}, \"{name}\");");
        }
    }
    reg.push_str("    };\n}\n");

    fs::write(out.join("msg.rs"), msg_rs).expect("write msg.rs");
    fs::write(out.join("srv.rs"), srv_rs).expect("write srv.rs");
    fs::write(out.join("action.rs"), action_rs).expect("write action.rs");
    fs::write(out.join("registry.rs"), reg).expect("write registry.rs");
}

fn read_dir(dir: &Path, ext: &str) -> Vec<(String, String)> {
    let mut files: Vec<_> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = p.file_stem().expect("stem").to_string_lossy().into_owned();
            let text = fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (name, text)
        })
        .collect()
}

fn split_parts(text: &str) -> Vec<String> {
    let mut parts = vec![String::new()];
    for line in text.lines() {
        if line.trim() == "---" {
            parts.push(String::new());
        } else if let Some(last) = parts.last_mut() {
            last.push_str(line);
            last.push('\n');
        }
    }
    parts
}

struct FieldDef {
    name: String,
    rust_type: String,
    ros_type: String,
    is_bytes: bool,
}

struct ConstDef {
    name: String,
    rust_type: String,
    value: String,
}

struct BlockDef {
    fields: Vec<FieldDef>,
    consts: Vec<ConstDef>,
}

fn strip_comment(line: &str) -> &str {
    match line.find('#') {
        Some(i) => &line[..i],
        None => line,
    }
}

fn parse_block(file: &str, text: &str) -> Result<BlockDef, String> {
    let mut fields = Vec::new();
    let mut consts = Vec::new();
    for (lineno, raw) in text.lines().enumerate() {
        let line = strip_comment(raw).trim();
        if line.is_empty() {
            continue;
        }
        let (ty, rest) = line
            .split_once(char::is_whitespace)
            .ok_or_else(|| format!("line {}: no field name in {raw:?}", lineno + 1))?;
        let rest = rest.trim();
        if let Some((name, value)) = rest.split_once('=') {
            let (rust_type, _, _) = map_type(file, ty)?;
            let value = value.trim().to_string();
            let rust_type = if rust_type == "String" {
                "&'static str".to_string()
            } else {
                rust_type
            };
            let value = if rust_type == "&'static str" && !value.starts_with('"') {
                format!("{value:?}")
            } else {
                value
            };
            consts.push(ConstDef {
                name: name.trim().to_string(),
                rust_type,
                value,
            });
            continue;
        }
        let name = rest
            .split_whitespace()
            .next()
            .unwrap_or_default()
            .to_string();
        if rest.split_whitespace().count() > 1 {
            return Err(format!(
                "line {}: default values are not supported: {raw:?}",
                lineno + 1
            ));
        }
        let (rust_type, ros_type, is_bytes) = map_type(file, ty)?;
        fields.push(FieldDef {
            name,
            rust_type,
            ros_type,
            is_bytes,
        });
    }
    if fields.is_empty() {
        fields.push(FieldDef {
            name: "structure_needs_at_least_one_member".into(),
            rust_type: "u8".into(),
            ros_type: "uint8".into(),
            is_bytes: false,
        });
    }
    Ok(BlockDef { fields, consts })
}

/// Maps a .msg type to (Rust type, rosidl Python spelling, is byte sequence).
fn map_type(file: &str, ty: &str) -> Result<(String, String, bool), String> {
    let (base, array) = match ty.find('[') {
        Some(i) => (&ty[..i], Some(&ty[i..])),
        None => (ty, None),
    };
    let base = base.split("<=").next().unwrap_or(base);
    let (rust, ros) = match base {
        "bool" => ("bool".to_string(), "boolean".to_string()),
        "byte" => ("u8".to_string(), "octet".to_string()),
        "char" => ("u8".to_string(), "uint8".to_string()),
        "int8" => ("i8".to_string(), "int8".to_string()),
        "uint8" => ("u8".to_string(), "uint8".to_string()),
        "int16" => ("i16".to_string(), "int16".to_string()),
        "uint16" => ("u16".to_string(), "uint16".to_string()),
        "int32" => ("i32".to_string(), "int32".to_string()),
        "uint32" => ("u32".to_string(), "uint32".to_string()),
        "int64" => ("i64".to_string(), "int64".to_string()),
        "uint64" => ("u64".to_string(), "uint64".to_string()),
        "float32" => ("f32".to_string(), "float".to_string()),
        "float64" => ("f64".to_string(), "double".to_string()),
        "string" => ("String".to_string(), "string".to_string()),
        "wstring" => return Err(format!("{file}: wstring is not supported")),
        "Header" => (
            "crate::std_msgs::Header".to_string(),
            "std_msgs/Header".to_string(),
        ),
        other => match other.split_once('/') {
            Some((pkg, name)) if pkg == PACKAGE => {
                (format!("crate::msg::{name}"), other.to_string())
            }
            Some((pkg, name)) => (format!("crate::{pkg}::{name}"), other.to_string()),
            None => (format!("crate::msg::{other}"), format!("{PACKAGE}/{other}")),
        },
    };
    let is_byte = ros == "uint8" || ros == "octet";
    Ok(match array {
        None => (rust, ros, false),
        Some("[]") => (format!("Vec<{rust}>"), format!("sequence<{ros}>"), is_byte),
        Some(a) if a.starts_with("[<=") => {
            let n = a.trim_start_matches("[<=").trim_end_matches(']');
            (
                format!("Vec<{rust}>"),
                format!("sequence<{ros}, {n}>"),
                is_byte,
            )
        }
        Some(a) => {
            let n: usize = a
                .trim_start_matches('[')
                .trim_end_matches(']')
                .parse()
                .map_err(|_| format!("{file}: bad array {a}"))?;
            if n > 32 {
                return Err(format!(
                    "{file}: fixed arrays over 32 elements need serde-big-array"
                ));
            }
            (format!("[{rust}; {n}]"), format!("{ros}[{n}]"), false)
        }
    })
}

fn rust_ident(name: &str) -> String {
    const KEYWORDS: &[&str] = &[
        "type", "match", "fn", "struct", "enum", "impl", "mod", "move", "ref", "self", "loop",
        "use", "where", "box", "in", "as", "break", "const", "continue", "crate", "else", "extern",
        "false", "for", "if", "let", "mut", "pub", "return", "static", "super", "trait", "true",
        "unsafe", "while", "async", "await", "dyn", "abstract", "final", "override", "priv",
        "virtual", "yield",
    ];
    if KEYWORDS.contains(&name) {
        format!("r#{name}")
    } else {
        name.to_string()
    }
}

fn emit_struct(out: &mut String, rust_name: &str, ros_name: &str, def: &BlockDef) {
    let _ = writeln!(out, "crate::ros_message! {{");
    let _ = writeln!(out, "    #[doc = \"The `{ros_name}` type.\"]");
    let _ = writeln!(out, "    \"{ros_name}\" => pub struct {rust_name} {{");
    for f in &def.fields {
        if f.is_bytes {
            let _ = writeln!(out, "        #[serde(with = \"serde_bytes\")]");
        }
        let _ = writeln!(
            out,
            "        {}: {} = \"{}\",",
            rust_ident(&f.name),
            f.rust_type,
            f.ros_type
        );
    }
    let _ = writeln!(out, "    }}\n}}");
    if !def.consts.is_empty() {
        let _ = writeln!(out, "impl {rust_name} {{");
        for c in &def.consts {
            let _ = writeln!(
                out,
                "    pub const {}: {} = {};",
                c.name, c.rust_type, c.value
            );
        }
        let _ = writeln!(out, "}}");
    }
    out.push('\n');
}
