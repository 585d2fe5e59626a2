//! Profiles: named sets of settings beyond the paper that work together,
//! laid over a configuration by one key, `profile = "NAME"` (docs/model.md
//! §13.9).
//!
//! A profile is a TOML layer between the preset and the user's file and
//! `--set` overrides, so every setting it makes can still be overridden.
//! A profile's content may change as studies decide it, so each content is
//! a numbered version that stays here for good: a configuration names the
//! version it was made with (`profile_version`, the latest when it names
//! none), and a run's record holds it, so a record reruns, and an
//! experiment resumes, as it ran.

/// One version of a profile.
struct Profile {
    name: &'static str,
    version: u32,
    /// What it is for.
    purpose: &'static str,
    /// Its settings as TOML.
    settings: &'static str,
}

/// Every version of every profile, each name's versions in increasing order.
const PROFILES: [Profile; 4] = [
    Profile {
        name: "deploy",
        version: 1,
        purpose: "the search options the pilot of docs/study/search supports: tuned real constants, \
                  elites, islands with restarts and the hall of fame",
        settings: "[gp]
tune_every = 5
tune_best = 4
tune_evaluations = 100
elites = 5
islands = 4
migration_interval = 10
migrants = 2
island_restart = 25
hall_of_fame = true
",
    },
    Profile {
        name: "deploy",
        version: 2,
        purpose: "tuned real constants, elites, islands fed by a nursery, and the hall of fame \
                  (docs/study/deploy/README.md has the pilots that chose them)",
        settings: "[gp]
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
    },
    Profile {
        name: "deploy",
        version: 3,
        purpose: "tuned real constants with damping completion, elites, islands fed by a nursery, \
                  and the hall of fame (docs/study/deploy/README.md has the pilots that chose them)",
        settings: "[gp]
tune_every = 5
tune_best = 4
tune_evaluations = 100
tune_damping = true
elites = 5
islands = 4
migration_interval = 10
migrants = 2
nursery_every = 20
hall_of_fame = true
",
    },
    Profile {
        name: "deploy",
        version: 4,
        purpose: "version 3 trained on half and twice the default slope and on both composite \
                  trajectories too, so that the champions are unpenalized where a drive runs \
                  them (docs/study/deploy/README.md has the pilot)",
        settings: "[gp]
tune_every = 5
tune_best = 4
tune_evaluations = 100
tune_damping = true
elites = 5
islands = 4
migration_interval = 10
migrants = 2
nursery_every = 20
hall_of_fame = true

[servo]
extra_trajectories = [{ kind = \"learning\", slope = 0.05 }, { kind = \"learning\", slope = 0.2 }, { kind = \"composite-a\" }, { kind = \"composite-b\" }]
",
    },
];

/// The names of the profiles.
pub fn profile_names() -> Vec<&'static str> {
    let mut names: Vec<&str> = PROFILES.iter().map(|p| p.name).collect();
    names.dedup();
    names
}

/// The latest version of the profile `name`.
pub fn latest_version(name: &str) -> Result<u32, String> {
    find(name, None).map(|p| p.version)
}

/// Version `version` of the profile `name` (the latest when `None`); the
/// error says which profiles or versions exist.
fn find(name: &str, version: Option<u32>) -> Result<&'static Profile, String> {
    let versions: Vec<&Profile> = PROFILES.iter().filter(|p| p.name == name).collect();
    let Some(latest) = versions.last() else {
        return Err(format!(
            "profile = \"{name}\" is not a profile; known: {}",
            profile_names().join(", ")
        ));
    };
    match version {
        None => Ok(latest),
        Some(v) => versions
            .iter()
            .find(|p| p.version == v)
            .copied()
            .ok_or_else(|| {
                format!(
                    "profile_version = {v}: profile \"{name}\" has versions 1 to {}",
                    latest.version
                )
            }),
    }
}

/// The settings of version `version` (the latest when `None`) of the
/// profile `name` as a TOML table.
pub fn profile_layer(name: &str, version: Option<u32>) -> Result<toml::Table, String> {
    let profile = find(name, version)?;
    Ok(profile
        .settings
        .parse()
        .expect("the built-in profiles are valid TOML"))
}

/// What the latest version of the profile `name` sets, as TOML comment
/// lines (for `config --show`).
pub fn profile_comment(name: &str) -> Result<String, String> {
    let profile = find(name, None)?;
    let mut out = format!(
        "# profile \"{name}\" (version {}): {}; it sets (each can be overridden):\n",
        profile.version, profile.purpose
    );
    let mut table = String::new();
    for line in profile.settings.lines() {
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
    fn every_profile_version_parses_and_the_latest_is_listed() {
        for profile in &PROFILES {
            let layer = profile_layer(profile.name, Some(profile.version)).unwrap();
            assert!(layer.contains_key("gp"), "{}", profile.name);
        }
        let comment = profile_comment("deploy").unwrap();
        assert!(comment.contains("(version 4)"), "{comment}");
        assert!(comment.contains("#   gp.nursery_every = 20"), "{comment}");
        assert!(comment.contains("#   gp.tune_damping = true"), "{comment}");
        assert!(
            comment
                .contains("#   servo.extra_trajectories = [{ kind = \"learning\", slope = 0.05 }"),
            "{comment}"
        );
        assert_eq!(latest_version("deploy"), Ok(4));
        // Version 3 is version 4 trained on the learning trajectory alone.
        let third = profile_layer("deploy", Some(3)).unwrap();
        assert!(!third.contains_key("servo"), "{third}");
        let fourth = profile_layer("deploy", Some(4)).unwrap();
        assert_eq!(
            fourth["servo"]["extra_trajectories"]
                .as_array()
                .map(Vec::len),
            Some(4)
        );
        // Version 2 is version 3 without damping completion.
        let second = profile_layer("deploy", Some(2)).unwrap().to_string();
        assert!(!second.contains("tune_damping"), "{second}");
        // Version 1 is what the first deploy runs ran, kept for their records.
        let first = profile_layer("deploy", Some(1)).unwrap().to_string();
        assert!(first.contains("island_restart = 25"), "{first}");
        assert!(!first.contains("nursery_every"), "{first}");
        let err = profile_layer("fast", None).unwrap_err();
        assert!(
            err.contains("\"fast\" is not a profile; known: deploy"),
            "{err}"
        );
        let err = profile_layer("deploy", Some(7)).unwrap_err();
        assert!(
            err.contains("profile_version = 7: profile \"deploy\" has versions 1 to 4"),
            "{err}"
        );
    }
}
