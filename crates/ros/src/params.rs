//! The node's settings as ROS 2 parameters: [`NodeConfig`] flattened to dotted names
//! (`control.rate_hz`, `window.frames`, ...), set at start by `-p name:=value` and
//! `--params-file`, read and changed while the node runs through the parameter services
//! (`ros2 param list|get|set`).
//!
//! ```
//! use ros2_client::ParameterValue;
//! let config = rung_ros::NodeConfig::default();
//! let params = rung_ros::params::of(&config);
//! assert!(params.contains(&("window.frames".to_string(), ParameterValue::Integer(5))));
//! let faster = rung_ros::params::apply(&config, "control.rate_hz", &ParameterValue::Double(100.0)).unwrap();
//! assert_eq!(faster.control.rate_hz, 100.0);
//! assert!(rung_ros::params::apply(&config, "control.rate_hz", &ParameterValue::Double(-1.0)).is_err());
//! ```

use std::path::Path;

use ros2_client::ParameterValue;

use crate::{NodeConfig, NodeError};

/// Settings fixed once the node has started: its topics and QoS (remap topics instead).
const READ_ONLY: [&str; 2] = ["topics.", "qos."];

fn flatten(prefix: &str, value: &toml::Value, out: &mut Vec<(String, ParameterValue)>) {
    match value {
        toml::Value::Table(table) => {
            for (key, v) in table {
                let name = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
                flatten(&name, v, out);
            }
        }
        other => {
            if let Some(p) = to_parameter(other) {
                out.push((prefix.to_string(), p));
            }
        }
    }
}

fn to_parameter(value: &toml::Value) -> Option<ParameterValue> {
    Some(match value {
        toml::Value::Boolean(b) => ParameterValue::Boolean(*b),
        toml::Value::Integer(i) => ParameterValue::Integer(*i),
        toml::Value::Float(f) => ParameterValue::Double(*f),
        toml::Value::String(s) => ParameterValue::String(s.clone()),
        toml::Value::Array(items) => {
            if items.iter().all(|i| i.is_float() || i.is_integer()) {
                ParameterValue::DoubleArray(
                    items.iter().filter_map(|i| i.as_float().or(i.as_integer().map(|v| v as f64))).collect(),
                )
            } else {
                ParameterValue::StringArray(items.iter().map(|i| i.as_str().unwrap_or_default().to_string()).collect())
            }
        }
        _ => return None,
    })
}

/// `value` as the TOML type of `like` (an integer setting takes an integer, a float one a
/// double or an integer).
fn to_toml(value: &ParameterValue, like: &toml::Value) -> Result<toml::Value, String> {
    Ok(match (value, like) {
        (ParameterValue::Boolean(b), toml::Value::Boolean(_)) => toml::Value::Boolean(*b),
        (ParameterValue::Integer(i), toml::Value::Integer(_)) => toml::Value::Integer(*i),
        (ParameterValue::Integer(i), toml::Value::Float(_)) => toml::Value::Float(*i as f64),
        (ParameterValue::Double(f), toml::Value::Float(_)) => toml::Value::Float(*f),
        (ParameterValue::String(s), toml::Value::String(_)) => toml::Value::String(s.clone()),
        (ParameterValue::DoubleArray(v), toml::Value::Array(_)) => {
            toml::Value::Array(v.iter().map(|f| toml::Value::Float(*f)).collect())
        }
        (ParameterValue::StringArray(v), toml::Value::Array(_)) => {
            toml::Value::Array(v.iter().map(|s| toml::Value::String(s.clone())).collect())
        }
        (given, _) => return Err(format!("takes a {} value, not {given:?}", like.type_str())),
    })
}

fn table(config: &NodeConfig) -> toml::Value {
    toml::Value::try_from(config).expect("the node config serializes to TOML")
}

/// Every setting as a parameter, by dotted name.
pub fn of(config: &NodeConfig) -> Vec<(String, ParameterValue)> {
    let mut out = Vec::new();
    flatten("", &table(config), &mut out);
    out
}

/// `config` with the setting `name` set to `value`, checked; the error says why not.
pub fn apply(config: &NodeConfig, name: &str, value: &ParameterValue) -> Result<NodeConfig, String> {
    let mut root = table(config);
    let mut slot = &mut root;
    for part in name.split('.') {
        slot = slot
            .as_table_mut()
            .and_then(|t| t.get_mut(part))
            .ok_or_else(|| format!("the node has no parameter {name:?} (`ros2 param list` shows them)"))?;
    }
    if slot.is_table() {
        return Err(format!("{name:?} is a group of parameters; set one of its members"));
    }
    *slot = to_toml(value, slot).map_err(|e| format!("{name} {e}"))?;
    let changed: NodeConfig = root.try_into().map_err(|e: toml::de::Error| format!("{name}: {}", e.message()))?;
    changed.validate().map_err(|e| e.to_string())?;
    Ok(changed)
}

/// Whether `name` may change while the node runs.
pub fn is_read_only(name: &str) -> bool {
    READ_ONLY.iter().any(|p| name.starts_with(p))
}

/// A `-p name:=value` value as ROS parses it: YAML (`5` an integer, `1.5` a double, `true` a
/// boolean, `[1.0, 2.0]` an array), else a string.
pub fn parse_value(text: &str) -> ParameterValue {
    match serde_yaml_ng::from_str::<serde_yaml_ng::Value>(text) {
        Ok(v) => from_yaml(&v).unwrap_or_else(|| ParameterValue::String(text.to_string())),
        Err(_) => ParameterValue::String(text.to_string()),
    }
}

fn from_yaml(v: &serde_yaml_ng::Value) -> Option<ParameterValue> {
    use serde_yaml_ng::Value as Y;
    Some(match v {
        Y::Bool(b) => ParameterValue::Boolean(*b),
        Y::Number(n) if n.is_i64() => ParameterValue::Integer(n.as_i64()?),
        Y::Number(n) => ParameterValue::Double(n.as_f64()?),
        Y::String(s) => ParameterValue::String(s.clone()),
        Y::Sequence(items) if items.iter().all(|i| i.is_number()) => {
            ParameterValue::DoubleArray(items.iter().filter_map(|i| i.as_f64()).collect())
        }
        Y::Sequence(items) if items.iter().all(|i| i.is_string()) => {
            ParameterValue::StringArray(items.iter().filter_map(|i| i.as_str().map(String::from)).collect())
        }
        Y::Sequence(items) if items.iter().all(|i| i.is_bool()) => {
            ParameterValue::BooleanArray(items.iter().filter_map(|i| i.as_bool()).collect())
        }
        _ => return None,
    })
}

/// The parameters a ROS 2 params file gives the node `node_name`: its own section and the
/// `/**` wildcard's, `ros__parameters` nested by dots.
///
/// ```
/// let dir = std::env::temp_dir().join(format!("rung-params-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let file = dir.join("params.yaml");
/// std::fs::write(&file, "/**:\n  ros__parameters:\n    use_sim_time: true\nrung_auto:\n  ros__parameters:\n    control:\n      rate_hz: 25.0\n").unwrap();
/// let p = rung_ros::params::read_file(&file, "rung_auto").unwrap();
/// assert_eq!(p.len(), 2);
/// assert_eq!(p[1], ("control.rate_hz".to_string(), ros2_client::ParameterValue::Double(25.0)));
/// ```
pub fn read_file(path: &Path, node_name: &str) -> Result<Vec<(String, ParameterValue)>, NodeError> {
    let fail = |message: String| NodeError::Config { what: format!("--params-file {}", path.display()), message };
    let text = std::fs::read_to_string(path).map_err(|e| fail(format!("cannot read it: {e}")))?;
    let root: serde_yaml_ng::Value = serde_yaml_ng::from_str(&text).map_err(|e| fail(format!("not YAML: {e}")))?;
    let Some(nodes) = root.as_mapping() else {
        return Err(fail("give a mapping of node names to `ros__parameters`".into()));
    };
    let mut out = Vec::new();
    for (key, section) in nodes {
        let key = key.as_str().unwrap_or_default();
        let name = key.trim_start_matches('/');
        if !(key == "/**" || name == node_name || name.ends_with(&format!("/{node_name}"))) {
            continue;
        }
        let Some(params) = section.get("ros__parameters") else {
            return Err(fail(format!("{key}: no `ros__parameters` under it")));
        };
        collect("", params, &mut out).map_err(|e| fail(format!("{key}: {e}")))?;
    }
    Ok(out)
}

fn collect(prefix: &str, v: &serde_yaml_ng::Value, out: &mut Vec<(String, ParameterValue)>) -> Result<(), String> {
    if let Some(map) = v.as_mapping() {
        for (k, v) in map {
            let k = k.as_str().ok_or("a parameter name that is not a string")?;
            collect(&if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") }, v, out)?;
        }
        return Ok(());
    }
    let value = from_yaml(v).ok_or_else(|| format!("{prefix}: a value ROS parameters cannot hold"))?;
    out.push((prefix.to_string(), value));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_setting_round_trips_through_its_parameter() {
        let config = NodeConfig::default();
        for (name, value) in of(&config) {
            let back = apply(&config, &name, &value).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(back, config, "{name}");
        }
    }

    #[test]
    fn wrong_types_and_names_are_refused_with_the_reason() {
        let c = NodeConfig::default();
        let e = apply(&c, "window.frames", &ParameterValue::String("five".into())).unwrap_err();
        assert!(e.contains("window.frames takes a integer"), "{e}");
        let e = apply(&c, "window.nope", &ParameterValue::Integer(1)).unwrap_err();
        assert!(e.contains("no parameter \"window.nope\""), "{e}");
        let e = apply(&c, "window", &ParameterValue::Integer(1)).unwrap_err();
        assert!(e.contains("group"), "{e}");
        assert!(is_read_only("topics.cmd_vel") && !is_read_only("control.rate_hz"));
    }

    #[test]
    fn values_parse_as_ros_does() {
        assert_eq!(parse_value("5"), ParameterValue::Integer(5));
        assert_eq!(parse_value("2.5"), ParameterValue::Double(2.5));
        assert_eq!(parse_value("true"), ParameterValue::Boolean(true));
        assert_eq!(parse_value("[1, 2.5]"), ParameterValue::DoubleArray(vec![1.0, 2.5]));
        assert_eq!(parse_value("/camera/x"), ParameterValue::String("/camera/x".into()));
    }

    #[test]
    fn a_bad_params_file_gets_one_line() {
        let dir = std::env::temp_dir().join(format!("rung-params-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("p.yaml");
        std::fs::write(&file, "rung_auto:\n  parameters: {}\n").unwrap();
        let e = read_file(&file, "rung_auto").unwrap_err().to_string();
        assert!(e.contains("no `ros__parameters`") && !e.contains('\n'), "{e}");
        let e = read_file(&dir.join("missing.yaml"), "x").unwrap_err().to_string();
        assert!(e.contains("cannot read it"), "{e}");
    }
}
