//! A settings struct as the command line that clap parses back into it. Each field is its flag
//! (`--field-name`, kebab-case, as clap derives it): written once, as the field's name, and
//! read by both sides. The round-trip tests (`tests/round_trip.rs`) parse what this renders
//! for every service kind and compare.

use serde::Serialize;
use serde_json::Value;

/// `--name value` for each field of `settings` (in the names' order: clap takes flags in any
/// order): `--flag` for a true bool and nothing for a false one, nothing for a `None`, the flag
/// again for each element of a list. Nested structs are flattened (`#[serde(flatten)]`, as `#[command(flatten)]`).
///
/// # Panics
/// On a nested struct that is not flattened, or a settings type that is not a struct: a
/// programming error the round-trip tests catch.
pub fn to_args<T: Serialize>(settings: &T) -> Vec<String> {
    let Value::Object(fields) =
        serde_json::to_value(settings).expect("service settings serialize to JSON")
    else {
        panic!("service settings are a struct of flags");
    };
    let mut args = Vec::new();
    for (name, value) in fields {
        let flag = format!("--{name}");
        match value {
            Value::Null | Value::Bool(false) => {}
            Value::Bool(true) => args.push(flag),
            Value::Array(items) => {
                for item in items {
                    args.extend([flag.clone(), scalar(&name, item)]);
                }
            }
            other => args.extend([flag, scalar(&name, other)]),
        }
    }
    args
}

fn scalar(name: &str, value: Value) -> String {
    match value {
        Value::String(s) => s,
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        other => panic!("--{name}: a flag's value is a number or a string, found {other}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    #[serde(rename_all = "kebab-case")]
    struct Example {
        give_up_s: f64,
        model: Option<String>,
        ledger: Option<String>,
        tracks: bool,
        quiet: bool,
        net_connect: Vec<String>,
    }

    #[test]
    fn each_field_is_its_flag() {
        let args = to_args(&Example {
            give_up_s: 2.5,
            model: Some("m.model".into()),
            ledger: None,
            tracks: true,
            quiet: false,
            net_connect: vec!["tcp/a:1".into(), "tcp/b:2".into()],
        });
        assert_eq!(
            args,
            [
                "--give-up-s",
                "2.5",
                "--model",
                "m.model",
                "--net-connect",
                "tcp/a:1",
                "--net-connect",
                "tcp/b:2",
                "--tracks",
            ]
        );
    }

    #[test]
    #[should_panic(expected = "a struct of flags")]
    fn settings_are_a_struct() {
        to_args(&3u8);
    }
}
