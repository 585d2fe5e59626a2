//! A run's hall of fame on disk (docs/model.md §13.6): the Pareto front of
//! (J, complexity) as `pareto.json` and `pareto.csv`, and the choice of one
//! member by a command that reads the run.
//!
//! A run made with `gp.hall_of_fame = true` writes both files beside
//! `run.json`, together and atomically, one row per member, simplest first
//! (index 0). Each row holds the member's applied tree (what `best.sexp`
//! holds for the champion, so every command simulates what the fitness
//! simulated), its J as the engine scored it, the MSE and oscillation counts
//! of one more simulation, its complexity (nodes of the simplified applied
//! tree) and size (nodes of the applied tree), and the generation it was
//! found in. `pareto.json` is what the program reads back ([`read_front`]);
//! `pareto.csv` is the same rows for a spreadsheet.
//!
//! [`select`] picks a member by its index ([`Pick::Member`]) or as the best
//! J within a node budget ([`Pick::MaxNodes`]).

use std::path::{Path, PathBuf};

use codegen::Tree;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::engine::{FameEntry, HallOfFame};
use crate::eval::SimEvaluator;
use crate::json_float::{finite_or_null, null_as_infinity};
use crate::runs::atomic_file::{naming_path, write_atomic_all};
use crate::runs::tool_version;
use crate::sim::CsvNumber;

/// The front as JSON, the file the program reads.
pub const PARETO_JSON: &str = "pareto.json";
/// The front as CSV, the same rows.
pub const PARETO_CSV: &str = "pareto.csv";

/// One member of the front as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParetoMember {
    /// Its place on the front, 0 = simplest.
    pub index: usize,
    /// The applied tree as an s-expression (under `gp.symmetry = "odd"` the
    /// odd part of the evolved tree), as `best.sexp` holds the champion.
    pub expr: String,
    /// Its fitness J (with the penalty, if it applied); `null` means +∞.
    #[serde(
        serialize_with = "finite_or_null",
        deserialize_with = "null_as_infinity"
    )]
    pub j: f64,
    /// Its mean squared tracking error over the fitness windows (`null`: +∞).
    #[serde(
        serialize_with = "finite_or_null",
        deserialize_with = "null_as_infinity"
    )]
    pub mse: f64,
    /// Zero crossings of its control signal.
    pub zero_crossings: u32,
    /// Direction changes within the fitness windows, recorded only when the
    /// penalty counts them (as for the champion in `run.json`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction_changes: Option<u32>,
    /// Nodes of its simplified applied tree, the front's second objective.
    pub complexity: usize,
    /// Nodes of its applied tree.
    pub size: usize,
    /// The generation it was found in.
    pub generation: usize,
}

impl ParetoMember {
    /// The member's tree, parsed from its expression.
    pub fn tree(&self) -> Result<Tree, codegen::ParseError> {
        codegen::parse(&self.expr)
    }
}

/// Everything `pareto.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParetoFile {
    /// Program and version that wrote the file.
    pub tool: String,
    /// The front, simplest first.
    pub members: Vec<ParetoMember>,
}

/// The rows of `front`'s members under the run's evaluator: each applied
/// tree simulated once more for its MSE and counts (in parallel, in order).
fn members_of(evaluator: &SimEvaluator, front: &[FameEntry]) -> Vec<ParetoMember> {
    let fitness = &evaluator.scenario().params().fitness;
    front
        .par_iter()
        .with_max_len(1)
        .enumerate()
        .map(|(index, entry)| {
            let outcome = evaluator.outcome(&entry.tree);
            let applied = evaluator.applied(&entry.tree);
            ParetoMember {
                index,
                expr: applied.to_string(),
                j: entry.fitness,
                mse: outcome.mse,
                zero_crossings: outcome.zero_crossings,
                direction_changes: fitness.recorded_direction_changes(outcome.direction_changes),
                complexity: entry.complexity,
                size: applied.len(),
                generation: entry.generation,
            }
        })
        .collect()
}

/// Writes `pareto.json` and `pareto.csv` of `front` into `dir`, together
/// and atomically; returns the rows written.
pub fn write_front(
    dir: &Path,
    evaluator: &SimEvaluator,
    front: &[FameEntry],
) -> std::io::Result<Vec<ParetoMember>> {
    let members = members_of(evaluator, front);
    let file = ParetoFile {
        tool: tool_version(),
        members,
    };
    let mut json = serde_json::to_string_pretty(&file).map_err(std::io::Error::other)?;
    json.push('\n');
    let csv = to_csv(&file.members);
    write_atomic_all(&[
        (&dir.join(PARETO_JSON), json.as_bytes()),
        (&dir.join(PARETO_CSV), csv.as_bytes()),
    ])?;
    Ok(file.members)
}

/// What a finished run leaves of its hall of fame: the front's files when
/// the engine kept one, else none (a front an earlier run left in `dir` is
/// removed, so the files always belong to the run beside them).
pub fn write_front_of(
    dir: &Path,
    evaluator: &SimEvaluator,
    front: Option<&HallOfFame>,
) -> std::io::Result<()> {
    match front {
        Some(front) => write_front(dir, evaluator, front.members()).map(|_| ()),
        None => remove_front(dir),
    }
}

/// Removes `pareto.json` and `pareto.csv` from `dir` if present.
fn remove_front(dir: &Path) -> std::io::Result<()> {
    for name in [PARETO_JSON, PARETO_CSV] {
        let path = dir.join(name);
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(naming_path(e, "remove", &path)),
        }
    }
    Ok(())
}

/// The CSV columns, `direction_changes` only when the members record it.
fn to_csv(members: &[ParetoMember]) -> String {
    let counted = members.iter().any(|m| m.direction_changes.is_some());
    let mut header = vec!["index", "expr", "j", "mse", "zero_crossings"];
    if counted {
        header.push("direction_changes");
    }
    header.extend(["complexity", "size", "generation"]);
    let mut out = header.join(",");
    out.push('\n');
    for m in members {
        // The s-expression printer writes no comma or quote, so the
        // expression is one plain field.
        let mut row = vec![
            m.index.to_string(),
            m.expr.clone(),
            CsvNumber(m.j).to_string(),
            CsvNumber(m.mse).to_string(),
            m.zero_crossings.to_string(),
        ];
        if counted {
            row.push(m.direction_changes.map_or(String::new(), |d| d.to_string()));
        }
        row.extend([
            m.complexity.to_string(),
            m.size.to_string(),
            m.generation.to_string(),
        ]);
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// The path of `dir`'s `pareto.json`.
pub fn front_path(dir: &Path) -> PathBuf {
    dir.join(PARETO_JSON)
}

/// Reads the front of the run in `dir`; errors name the file and say what
/// is wrong with it (missing, truncated, malformed, not a front).
pub fn read_front(dir: &Path) -> Result<Vec<ParetoMember>, String> {
    let path = front_path(dir);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(format!(
                "{} is missing: the run kept no Pareto front (gp.hall_of_fame was off)",
                path.display()
            ));
        }
        Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
    };
    let file: ParetoFile = serde_json::from_str(&text).map_err(|e| {
        if e.is_eof() {
            format!("{}: truncated ({e})", path.display())
        } else {
            format!("{}: malformed ({e})", path.display())
        }
    })?;
    check_front(&file.members).map_err(|e| format!("{}: malformed ({e})", path.display()))?;
    Ok(file.members)
}

/// That `members` form a front as written: indices 0, 1, …, complexity
/// strictly ascending, J finite and strictly descending, each expression a tree.
fn check_front(members: &[ParetoMember]) -> Result<(), String> {
    for (i, m) in members.iter().enumerate() {
        if m.index != i {
            return Err(format!("member {i} has index {}", m.index));
        }
        if !m.j.is_finite() {
            return Err(format!("member {i} has J = {}, not a finite number", m.j));
        }
        m.tree()
            .map_err(|e| format!("member {i}: expr is not a controller: {e}"))?;
        if let Some(prev) = i.checked_sub(1).map(|p| &members[p])
            && (m.complexity <= prev.complexity || m.j >= prev.j)
        {
            return Err(format!(
                "member {i} (complexity {}, J {:e}) does not follow member {} \
                 (complexity {}, J {:e}): a front's complexity rises and its J falls",
                m.complexity,
                m.j,
                i - 1,
                prev.complexity,
                prev.j
            ));
        }
    }
    Ok(())
}

/// How a member of the front is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pick {
    /// The member with this index (0 = simplest).
    Member(usize),
    /// The member with the lowest J among those with complexity at most this.
    MaxNodes(usize),
}

/// Why no member could be chosen.
#[derive(Debug, PartialEq, Eq, thiserror::Error)]
pub enum SelectError {
    /// The front has no members at all.
    #[error("the Pareto front has no members")]
    Empty,
    /// The index is past the end of the front.
    #[error("the Pareto front has {count} members, numbered 0 to {last}; there is no member {index}", last = .count - 1)]
    NoSuchMember {
        /// The index asked for.
        index: usize,
        /// The members there are.
        count: usize,
    },
    /// Even the simplest member is over the budget.
    #[error(
        "no member has at most {max_nodes} simplified nodes: the simplest member of the \
         Pareto front has {simplest}"
    )]
    OverBudget {
        /// The budget asked for.
        max_nodes: usize,
        /// The simplest member's complexity.
        simplest: usize,
    },
}

/// The member `pick` chooses.
pub fn select(members: &[ParetoMember], pick: Pick) -> Result<&ParetoMember, SelectError> {
    if members.is_empty() {
        return Err(SelectError::Empty);
    }
    match pick {
        Pick::Member(index) => members.get(index).ok_or(SelectError::NoSuchMember {
            index,
            count: members.len(),
        }),
        Pick::MaxNodes(max_nodes) => members
            .iter()
            .filter(|m| m.complexity <= max_nodes)
            // The lowest J; among equals (never on a valid front) the simpler.
            .min_by(|a, b| a.j.total_cmp(&b.j).then(a.complexity.cmp(&b.complexity)))
            .ok_or(SelectError::OverBudget {
                max_nodes,
                simplest: members.iter().map(|m| m.complexity).min().unwrap_or(0),
            }),
    }
}

/// A front member for unit tests (here and in the figure's).
#[cfg(test)]
pub(crate) fn test_member(index: usize, complexity: usize, j: f64) -> ParetoMember {
    ParetoMember {
        index,
        expr: "(- R P)".into(),
        j,
        mse: j,
        zero_crossings: 1,
        direction_changes: None,
        complexity,
        size: complexity + 2,
        generation: index,
    }
}

#[cfg(test)]
mod tests {
    use super::test_member as member;
    use super::*;

    #[test]
    fn picks_by_index_and_by_node_budget() {
        let front = vec![member(0, 3, 5.0), member(1, 7, 2.0), member(2, 12, 0.5)];
        assert_eq!(select(&front, Pick::Member(1)).unwrap().index, 1);
        assert_eq!(
            select(&front, Pick::Member(3)),
            Err(SelectError::NoSuchMember { index: 3, count: 3 })
        );
        assert_eq!(select(&front, Pick::MaxNodes(3)).unwrap().index, 0);
        assert_eq!(select(&front, Pick::MaxNodes(11)).unwrap().index, 1);
        assert_eq!(select(&front, Pick::MaxNodes(1000)).unwrap().index, 2);
        assert_eq!(
            select(&front, Pick::MaxNodes(2)),
            Err(SelectError::OverBudget {
                max_nodes: 2,
                simplest: 3
            })
        );
        assert_eq!(select(&[], Pick::Member(0)), Err(SelectError::Empty));
        let text = SelectError::NoSuchMember { index: 3, count: 3 }.to_string();
        assert!(
            text.contains("3 members") && text.contains("0 to 2"),
            "{text}"
        );
    }

    #[test]
    fn a_front_out_of_order_is_refused() {
        let good = vec![member(0, 3, 5.0), member(1, 7, 2.0)];
        assert_eq!(check_front(&good), Ok(()));
        let mut worse = good.clone();
        worse[1].j = 5.0;
        assert!(check_front(&worse).unwrap_err().contains("member 1"));
        let mut renumbered = good.clone();
        renumbered[1].index = 4;
        assert!(check_front(&renumbered).unwrap_err().contains("index 4"));
        let mut broken = good;
        broken[0].expr = "(+ R".into();
        assert!(check_front(&broken).unwrap_err().contains("member 0"));
    }

    #[test]
    fn the_csv_has_a_column_for_direction_changes_only_when_counted() {
        let mut front = vec![member(0, 3, 5.0), member(1, 7, 1e-12)];
        let csv = to_csv(&front);
        assert!(csv.starts_with("index,expr,j,mse,zero_crossings,complexity,size,generation\n"));
        assert!(csv.contains("\n1,(- R P),1e-12,1e-12,1,7,9,1\n"), "{csv}");
        front.iter_mut().for_each(|m| m.direction_changes = Some(4));
        let csv = to_csv(&front);
        assert!(csv.contains("zero_crossings,direction_changes,complexity"));
        assert!(csv.contains("\n0,(- R P),5,5,1,4,3,5,0\n"), "{csv}");
    }
}
