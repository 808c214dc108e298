//! Names: the scenario's and each arm's (one line of printable text, arms' unique and
//! without slashes), and the references to an arm or a task by name (`"arm"`, `"arm/k"`).

use super::check::{Check, Result};
use crate::raw;

/// The scenario's `name`: not empty, no control character.
pub(super) fn scenario_name(c: &Check<'_>, name: &str) -> Result<()> {
    if name.trim().is_empty() {
        return Err(c.err("name", "must not be empty"));
    }
    if let Some(ch) = name.chars().find(|ch| ch.is_control()) {
        return Err(c.err(
            "name",
            format!(
                "holds the control character {ch:?}: a name is one line of printable text (it names the run's log and outputs)"
            ),
        ));
    }
    Ok(())
}

/// No two arms share a name.
pub(super) fn unique_arm_names(c: &Check<'_>, arms: &[raw::Arm]) -> Result<()> {
    for (i, a) in arms.iter().enumerate() {
        if arms[..i].iter().any(|x| x.name == a.name) {
            return Err(c.err(
                &format!("arms[{i}].name"),
                format!("arm name {:?} is used twice", a.name),
            ));
        }
    }
    Ok(())
}

/// Each arm's name with its number of tasks, in file order: what references resolve
/// against.
pub(super) fn known(arms: &[raw::Arm]) -> Vec<(String, usize)> {
    arms.iter()
        .map(|a| (a.name.clone(), a.tasks.len()))
        .collect()
}

/// The `name` of the arm at `p`: not empty, no slash, no control character.
pub(super) fn arm_name(c: &Check<'_>, p: &str, name: &str) -> Result<()> {
    if name.trim().is_empty() || name.contains(['/', '\\']) {
        return Err(c.err(
            &format!("{p}.name"),
            "must be a non-empty name without slashes (it names files and channels)",
        ));
    }
    if let Some(ch) = name.chars().find(|ch| ch.is_control()) {
        return Err(c.err(
            &format!("{p}.name"),
            format!(
                "holds the control character {ch:?}: a name is one line of printable text (it names files and channels)"
            ),
        ));
    }
    Ok(())
}

/// `"arm"`: the arm of that name, from 0.
pub(super) fn arm_ref(
    c: &Check<'_>,
    field: &str,
    name: &str,
    names: &[(String, usize)],
) -> Result<usize> {
    names.iter().position(|(n, _)| n == name).ok_or_else(|| {
        let known: Vec<&str> = names.iter().map(|(n, _)| n.as_str()).collect();
        c.err(
            field,
            format!("unknown arm {name:?}; the arms are: {}", known.join(", ")),
        )
    })
}

/// `"arm/k"`: task k (from 1) of arm "arm", as (arm, task) from 0.
pub(super) fn task_ref(
    c: &Check<'_>,
    field: &str,
    text: &str,
    names: &[(String, usize)],
) -> Result<(usize, usize)> {
    let Some((name, k)) = text.rsplit_once('/') else {
        return Err(c.err(
            field,
            format!("{text:?}: write \"arm/k\", task k (from 1) of arm \"arm\""),
        ));
    };
    let arm = arm_ref(c, field, name, names)?;
    let count = names[arm].1;
    let task = match k.parse::<usize>() {
        Ok(k) if (1..=count).contains(&k) => k - 1,
        _ => {
            return Err(c.err(
                field,
                format!("arm {name:?} has tasks 1 to {count}, got {k:?}"),
            ));
        }
    };
    Ok((arm, task))
}
