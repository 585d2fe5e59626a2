//! Profiles: named sets of settings beyond the paper that work together,
//! laid over a configuration by one key, `profile = "NAME"` (docs/model.md
//! §13.9).
//!
//! A profile is a TOML layer between the preset and the user's file and
//! `--set` overrides, so every setting it makes can still be overridden. The
//! configuration a run records holds the profile's name and every value it
//! set, so the record reruns as it ran even if a later release changes the
//! profile.

/// The profiles: name, what it is for, its settings as TOML.
const PROFILES: [(&str, &str, &str); 1] = [(
    "deploy",
    "tuned real constants, elites, islands fed by a nursery, and the hall of fame \
     (docs/study/deploy/README.md has the pilots that chose them)",
    "[gp]
tune_every = 5
tune_best = 4
tune_evaluations = 100
elites = 5
islands = 4
migration_interval = 10
migrants = 2
nursery_every = 20
hall_of_fame = true
",
)];

/// The names of the profiles.
pub fn profile_names() -> Vec<&'static str> {
    PROFILES.iter().map(|(name, _, _)| *name).collect()
}

/// The profile `name`; the error says which profiles exist.
fn find(name: &str) -> Result<&'static (&'static str, &'static str, &'static str), String> {
    PROFILES.iter().find(|(n, _, _)| *n == name).ok_or_else(|| {
        format!(
            "profile = \"{name}\" is not a profile; known: {}",
            profile_names().join(", ")
        )
    })
}

/// The settings of the profile `name` as a TOML table.
pub fn profile_layer(name: &str) -> Result<toml::Table, String> {
    let (_, _, text) = find(name)?;
    Ok(text.parse().expect("the built-in profiles are valid TOML"))
}

/// What the profile `name` sets, as TOML comment lines (for `config --show`).
pub fn profile_comment(name: &str) -> Result<String, String> {
    let (_, purpose, text) = find(name)?;
    let mut out = format!("# profile \"{name}\": {purpose}; it sets (each can be overridden):\n");
    let mut table = String::new();
    for line in text.lines() {
        if line.starts_with('[') {
            table = line.trim_matches(['[', ']']).to_string() + ".";
        } else if !line.is_empty() {
            out.push_str(&format!("#   {table}{line}\n"));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_profile_parses_and_lists_its_settings() {
        for name in profile_names() {
            let layer = profile_layer(name).unwrap();
            assert!(layer.contains_key("gp"), "{name}");
            let comment = profile_comment(name).unwrap();
            assert!(comment.contains("#   gp.tune_every = 5"), "{comment}");
        }
        let err = profile_layer("fast").unwrap_err();
        assert!(
            err.contains("\"fast\" is not a profile; known: deploy"),
            "{err}"
        );
    }
}
