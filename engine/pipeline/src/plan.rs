//! What runs for a given scene, and why the rest is skipped.

use std::collections::HashSet;
use std::fmt;

use serde::Serialize;

use crate::{App, Need, PhaseOrder, PlanInput, Slot, SlotKind, Stage};

/// One stage's verdict.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PlanEntry {
    /// Stage name.
    pub stage: &'static str,
    /// Phase name.
    pub phase: &'static str,
    /// Registering plugin.
    pub plugin: &'static str,
    /// Whether it runs.
    pub run: bool,
    /// Why it runs (needs met) or why not (the first need not met).
    pub reason: String,
    /// Work inside the stage that is switched on or off for this scene.
    pub details: Vec<String>,
}

/// The verdict for every registered stage, in run order.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Plan {
    /// Entries in run order (the order of the stages given to [`Plan::decide`]).
    pub entries: Vec<PlanEntry>,
}

fn article(word: &str) -> &'static str {
    match word.chars().next() {
        Some(c) if "AEIOUaeiou".contains(c) => "an",
        _ => "a",
    }
}

impl Plan {
    /// Decides each stage in order. A need on a resource or buffer is met only by an earlier
    /// stage that runs and writes it (or by the application), so skipping cascades.
    #[must_use]
    pub fn decide<A: App>(stages: &[Stage<A>], input: &PlanInput<'_, A>) -> Self {
        let mut written: HashSet<Slot> = A::provided().into_iter().collect();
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
                details: match (run, stage.details) {
                    (true, Some(d)) => d(input),
                    _ => Vec::new(),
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
    pub fn phase<P: PhaseOrder>(&self, phase: P) -> impl Iterator<Item = &PlanEntry> {
        self.entries.iter().filter(move |e| e.phase == phase.name())
    }
}

fn slot_name<A: App>(slot: &Slot, input: &PlanInput<'_, A>) -> String {
    match slot.kind() {
        // The scene-file name where the component has one.
        SlotKind::Component => input
            .components
            .name_of(slot.id())
            .unwrap_or(slot.name())
            .to_string(),
        _ => slot.to_string(),
    }
}

fn met<A: App>(slot: &Slot, input: &PlanInput<'_, A>, written: &HashSet<Slot>) -> Option<usize> {
    match slot.count(input.world) {
        Some(n) => (n > 0).then_some(n),
        None => written.contains(slot).then_some(0),
    }
}

fn check<A: App>(
    need: &Need<A>,
    input: &PlanInput<'_, A>,
    written: &HashSet<Slot>,
) -> Result<String, String> {
    match need {
        Need::Slot(slot) => {
            let name = slot_name(slot, input);
            match (slot.kind(), met(slot, input, written)) {
                (SlotKind::Component, None) => {
                    Err(format!("no entity has {} {name} component", article(&name)))
                }
                (SlotKind::Component, Some(1)) => Ok(format!("1 entity with {name}")),
                (SlotKind::Component, Some(n)) => Ok(format!("{n} entities with {name}")),
                (_, Some(_)) => Ok(format!("{name} available")),
                (_, None) => Err(format!(
                    "{name} is not produced (the stage that writes it is skipped)"
                )),
            }
        }
        Need::AnySlot(slots) => match slots.iter().find(|s| met(s, input, written).is_some()) {
            Some(s) => Ok(format!("{} available", slot_name(s, input))),
            None => {
                let names: Vec<String> = slots.iter().map(|s| slot_name(s, input)).collect();
                Err(format!("none of {} is produced", names.join(", ")))
            }
        },
        Need::Tagged { tag, min, why } => {
            let (n, names) = input.components.count_tagged(input.world, *tag);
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
