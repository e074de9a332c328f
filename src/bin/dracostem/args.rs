//! A small std-only command-line parser: positionals plus `--flag` / `--key value`
//! options declared per subcommand, with readable errors for unknown or missing ones.

use std::collections::BTreeMap;

/// One option a subcommand accepts.
pub struct OptSpec {
    /// Long name without the dashes (`"json"`, `"seed"`); a one-letter name also
    /// matches `-x`.
    pub name: &'static str,
    /// Whether the option takes a value.
    pub takes_value: bool,
    /// Help text.
    pub help: &'static str,
}

/// Parsed arguments of a subcommand.
#[derive(Debug, Default)]
pub struct Args {
    /// Positional arguments in order.
    pub positional: Vec<String>,
    values: BTreeMap<&'static str, String>,
    flags: Vec<&'static str>,
}

impl Args {
    /// Parses `raw` against `specs`.
    pub fn parse(raw: &[String], specs: &[OptSpec]) -> Result<Args, String> {
        let mut args = Args::default();
        let mut i = 0;
        while i < raw.len() {
            let arg = &raw[i];
            i += 1;
            let name = match arg.strip_prefix("--").or_else(|| short_name(arg)) {
                Some(n) if !n.is_empty() => n,
                _ => {
                    args.positional.push(arg.clone());
                    continue;
                }
            };
            let (name, inline) = match name.split_once('=') {
                Some((n, v)) => (n, Some(v.to_string())),
                None => (name, None),
            };
            let spec = specs
                .iter()
                .find(|s| s.name == name)
                .ok_or_else(|| format!("unknown option `{arg}`"))?;
            if spec.takes_value {
                let value = match inline {
                    Some(v) => v,
                    None if i < raw.len() => {
                        i += 1;
                        raw[i - 1].clone()
                    }
                    None => return Err(format!("option `--{}` needs a value", spec.name)),
                };
                args.values.insert(spec.name, value);
            } else if inline.is_some() {
                return Err(format!("option `--{}` takes no value", spec.name));
            } else {
                args.flags.push(spec.name);
            }
        }
        Ok(args)
    }

    /// Whether flag `name` was given.
    pub fn flag(&self, name: &str) -> bool {
        self.flags.contains(&name)
    }

    /// The value of option `name`, if given.
    pub fn value(&self, name: &str) -> Option<&str> {
        self.values.get(name).map(String::as_str)
    }

    /// The value of option `name` parsed as `T`, if given.
    pub fn parsed<T: std::str::FromStr>(&self, name: &str) -> Result<Option<T>, String> {
        match self.value(name) {
            None => Ok(None),
            Some(v) => v
                .parse()
                .map(Some)
                .map_err(|_| format!("option `--{name}`: cannot parse `{v}`")),
        }
    }

    /// Exactly `n` positionals (named in `what` for the error message).
    pub fn expect_positional(&self, what: &[&str]) -> Result<(), String> {
        if self.positional.len() == what.len() {
            Ok(())
        } else {
            Err(format!(
                "expected {} ({}), got {} argument(s)",
                what.len(),
                what.join(", "),
                self.positional.len()
            ))
        }
    }
}

fn short_name(arg: &str) -> Option<&str> {
    let rest = arg.strip_prefix('-')?;
    (rest.len() == 1 && rest != "-").then_some(rest)
}

/// The placeholder of the value of option `name` in the help.
fn metavar(name: &str) -> &'static str {
    match name {
        "o" | "barycenters" => "FILE",
        "report" => "DIR",
        "seed" => "N",
        "background" => "LABEL",
        "method" => "draco-stem|draco|voronoi|layers[-stem]",
        "triangulation" => "star|cdt",
        "preset" => "default|hard",
        "shape" => "NX,NY,NZ",
        "anisotropy" => "AX,AY,AZ",
        "voxel-size" | "cell-size" | "warp" => "UM",
        _ => "X",
    }
}

/// Formats `specs` as help lines.
pub fn help_lines(specs: &[OptSpec]) -> String {
    let names: Vec<String> = specs
        .iter()
        .map(|s| {
            let name = if s.name.len() == 1 {
                format!("-{}", s.name)
            } else {
                format!("--{}", s.name)
            };
            if s.takes_value {
                format!("{name} {}", metavar(s.name))
            } else {
                name
            }
        })
        .collect();
    let width = names.iter().map(|n| n.chars().count()).max().unwrap_or(0);
    names
        .iter()
        .zip(specs)
        .map(|(name, s)| format!("  {name:<width$}  {}\n", s.help))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPECS: &[OptSpec] = &[
        OptSpec {
            name: "json",
            takes_value: false,
            help: "",
        },
        OptSpec {
            name: "seed",
            takes_value: true,
            help: "",
        },
        OptSpec {
            name: "o",
            takes_value: true,
            help: "",
        },
    ];

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn parses_flags_values_and_positionals() {
        let a = Args::parse(
            &strings(&["img.inr", "--json", "--seed", "5", "-o", "x.tif"]),
            SPECS,
        )
        .unwrap();
        assert_eq!(a.positional, vec!["img.inr"]);
        assert!(a.flag("json"));
        assert_eq!(a.parsed::<u64>("seed").unwrap(), Some(5));
        assert_eq!(a.value("o"), Some("x.tif"));
        let a = Args::parse(&strings(&["--seed=7"]), SPECS).unwrap();
        assert_eq!(a.value("seed"), Some("7"));
    }

    #[test]
    fn rejects_unknown_and_missing_values() {
        assert!(
            Args::parse(&strings(&["--nope"]), SPECS)
                .unwrap_err()
                .contains("--nope")
        );
        assert!(
            Args::parse(&strings(&["--seed"]), SPECS)
                .unwrap_err()
                .contains("needs a value")
        );
        assert!(Args::parse(&strings(&["--json=1"]), SPECS).is_err());
        let a = Args::parse(&strings(&["--seed", "x"]), SPECS).unwrap();
        assert!(a.parsed::<u64>("seed").is_err());
    }
}
