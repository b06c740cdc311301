//! What runs for a given scene, and why the rest is skipped.

use std::collections::HashSet;
use std::fmt;

use serde::Serialize;

use crate::stage::{Need, PlanInput};
use crate::{Phase, Stage};

/// One stage's verdict.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PlanEntry {
    /// Stage name.
    pub stage: &'static str,
    /// Phase.
    pub phase: &'static str,
    /// Registering plugin.
    pub plugin: &'static str,
    /// Whether it runs.
    pub run: bool,
    /// Why it runs (needs met) or why not (the first need not met).
    pub reason: String,
    /// Work inside the stage that is switched on or off for this scene (`soft shadows: off
    /// (no light has a half_size > 0)`).
    pub details: Vec<String>,
}

/// The verdict for every registered stage, in run order.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Plan {
    /// Entries in run order.
    pub entries: Vec<PlanEntry>,
}

impl Plan {
    /// Decides each stage in order. A stage's resource needs are met only by earlier stages
    /// that run, so skipping cascades.
    #[must_use]
    pub fn decide(stages: &[Stage], input: &PlanInput<'_>) -> Self {
        let mut written: HashSet<&'static str> = HashSet::new();
        let mut entries = Vec::with_capacity(stages.len());
        for stage in stages {
            let mut reasons = Vec::new();
            let mut skip = None;
            for need in &stage.needs {
                match check(need, input, &written) {
                    Ok(r) => reasons.push(r),
                    Err(r) => {
                        skip = Some(r);
                        break;
                    }
                }
            }
            let run = skip.is_none();
            if run {
                written.extend(stage.writes.iter().copied());
            }
            let reason = skip.unwrap_or_else(|| {
                if reasons.is_empty() {
                    "always runs".to_string()
                } else {
                    reasons.join("; ")
                }
            });
            entries.push(PlanEntry {
                stage: stage.name,
                phase: stage.phase.name(),
                plugin: stage.plugin,
                run,
                reason,
                details: if run {
                    stage.details.map(|d| d(input)).unwrap_or_default()
                } else {
                    Vec::new()
                },
            });
        }
        Plan { entries }
    }

    /// The entry for `stage`.
    #[must_use]
    pub fn entry(&self, stage: &str) -> Option<&PlanEntry> {
        self.entries.iter().find(|e| e.stage == stage)
    }

    /// Whether `stage` runs.
    #[must_use]
    pub fn runs(&self, stage: &str) -> bool {
        self.entry(stage).is_some_and(|e| e.run)
    }

    /// Entries of one phase.
    pub fn phase(&self, phase: Phase) -> impl Iterator<Item = &PlanEntry> {
        self.entries.iter().filter(move |e| e.phase == phase.name())
    }
}

fn check(
    need: &Need,
    input: &PlanInput<'_>,
    written: &HashSet<&'static str>,
) -> Result<String, String> {
    match need {
        Need::Entities { component, count } => match count(input.world) {
            0 => Err(format!("no entity has a {component} component")),
            1 => Ok(format!("1 entity with {component}")),
            n => Ok(format!("{n} entities with {component}")),
        },
        Need::Resource(r) => {
            if written.contains(r) {
                Ok(format!("{r} available"))
            } else {
                Err(format!(
                    "{r} is not produced (the stage that writes it is skipped)"
                ))
            }
        }
        Need::AnyResource(rs) => match rs.iter().find(|r| written.contains(*r)) {
            Some(r) => Ok(format!("{r} available")),
            None => Err(format!("none of {} is produced", rs.join(", "))),
        },
        Need::Tagged { tag, min, why } => {
            let (n, names) = input.registry.count_tagged(input.world, tag);
            let list = if names.is_empty() {
                String::new()
            } else {
                format!(" ({})", names.join(", "))
            };
            if n >= *min {
                Ok(format!("{n} {tag} entities{list}"))
            } else if input.force_all {
                Ok(format!("{n} {tag} entities{list}: forced on"))
            } else {
                Err(format!("{n} {tag} entities{list}, fewer than {min}: {why}"))
            }
        }
        Need::Condition { check, .. } => check(input),
    }
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let width = self
            .entries
            .iter()
            .map(|e| e.stage.len())
            .max()
            .unwrap_or(0);
        for e in &self.entries {
            writeln!(
                f,
                "{:<10} {:<width$}  {:<4}  {}",
                e.phase,
                e.stage,
                if e.run { "run" } else { "skip" },
                e.reason
            )?;
            for d in &e.details {
                writeln!(f, "{:<10} {:<width$}        - {d}", "", "")?;
            }
        }
        Ok(())
    }
}
