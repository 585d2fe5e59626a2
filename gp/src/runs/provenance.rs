//! What produced a result besides the tool's version: the commit the
//! binary was built from and the CPU it ran on. Every `run.json` records
//! both (in `timing`, with the other figures that depend on the machine and
//! the binary rather than on the seed, so comparisons of runs skip them),
//! and the reports set the runs' commits beside the checkout's.

/// The git commit the binary was built from, `-dirty` when its sources
/// differed from it; `None` when it was built outside a git checkout
/// (`gp/build.rs` records it).
pub fn build_commit() -> Option<&'static str> {
    option_env!("SERVOGP_COMMIT")
}

/// This machine's CPU as `lscpu` names it, e.g. `AMD EPYC, CPU family 25,
/// model 17, AVX-512`; `None` where `/proc/cpuinfo` cannot be read.
pub fn cpu() -> Option<String> {
    cpu_from_cpuinfo(&std::fs::read_to_string("/proc/cpuinfo").ok()?)
}

/// [`cpu`] from the text of `/proc/cpuinfo` (its first processor).
fn cpu_from_cpuinfo(text: &str) -> Option<String> {
    let field = |key: &str| {
        text.lines()
            .take_while(|l| !l.trim().is_empty())
            .filter_map(|l| l.split_once(':'))
            .find(|(k, _)| k.trim() == key)
            .map(|(_, v)| v.trim().to_string())
    };
    let mut name = field("model name")?;
    if let Some(family) = field("cpu family") {
        name.push_str(&format!(", CPU family {family}"));
    }
    if let Some(model) = field("model") {
        name.push_str(&format!(", model {model}"));
    }
    if let Some(flags) = field("flags") {
        let avx512 = flags.split_whitespace().any(|f| f == "avx512f");
        name.push_str(if avx512 { ", AVX-512" } else { ", no AVX-512" });
    }
    Some(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cpu_is_named_as_lscpu_names_it() {
        let cpuinfo = "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 25\nmodel\t\t: 17\n\
                       model name\t: AMD EPYC\nflags\t\t: fpu sse2 avx2 avx512f avx512dq\n\n\
                       processor\t: 1\nmodel name\t: Other\n";
        assert_eq!(
            cpu_from_cpuinfo(cpuinfo).as_deref(),
            Some("AMD EPYC, CPU family 25, model 17, AVX-512")
        );
        let old = "cpu family\t: 23\nmodel\t\t: 1\nmodel name\t: AMD EPYC 7551 32-Core Processor\nflags\t\t: avx2 fma\n";
        assert_eq!(
            cpu_from_cpuinfo(old).as_deref(),
            Some("AMD EPYC 7551 32-Core Processor, CPU family 23, model 1, no AVX-512")
        );
        assert_eq!(cpu_from_cpuinfo("flags : avx2\n"), None);
    }
}
