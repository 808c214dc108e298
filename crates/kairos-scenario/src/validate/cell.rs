//! The cell's own values: the control period, the run's duration, gravity, the clearance
//! margin and the obstacles.

use super::check::{Bound, Check, Result, num};
use crate::limits::{MIN_DT, MIN_MARGIN, ticks_limit_words};
use crate::{DEFAULT_MARGIN, Obstacle, raw};
use kairos_model::Vec2;

/// `dt`: positive and at least [`MIN_DT`].
pub(super) fn dt(c: &Check<'_>, dt: f64) -> Result<f64> {
    let dt = c.positive("dt", dt)?;
    if dt < MIN_DT {
        return Err(c.err(
            "dt",
            format!(
                "must be at least {} s (no controller runs faster, and a second of it would be over {}), got {}",
                num(MIN_DT),
                ticks_limit_words(1),
                num(dt)
            ),
        ));
    }
    Ok(dt)
}

/// `duration` if given: positive, within the tick bounds, and no shorter than `dt`.
pub(super) fn duration(c: &Check<'_>, duration: Option<f64>, dt: f64) -> Result<Option<f64>> {
    let duration = match duration {
        Some(d) => Some(c.time("duration", c.positive("duration", d)?)?),
        None => None,
    };
    if let Some(duration) = duration
        && dt > duration
    {
        return Err(c.err(
            "dt",
            format!("must not exceed duration = {duration} s, got {dt}"),
        ));
    }
    Ok(duration)
}

/// `gravity` (default `[0, -9.81]`), each coordinate within its bound.
pub(super) fn gravity(c: &Check<'_>, gravity: Option<&[f64]>) -> Result<Vec2> {
    let gravity = c.vec2("gravity", gravity.unwrap_or(&[0.0, -9.81]))?;
    for i in 0..2 {
        c.within(&format!("gravity[{i}]"), gravity[i], Bound::Gravity)?;
    }
    Ok(gravity)
}

/// `margin` (default [`DEFAULT_MARGIN`]): a length of at least [`MIN_MARGIN`].
pub(super) fn margin(c: &Check<'_>, margin: Option<f64>) -> Result<f64> {
    let margin = c.positive("margin", margin.unwrap_or(DEFAULT_MARGIN))?;
    c.within("margin", margin, Bound::Length)?;
    if margin < MIN_MARGIN {
        return Err(c.err(
            "margin",
            format!("must be at least {MIN_MARGIN} m (the clearance certificate steps by a tenth of it), got {margin}"),
        ));
    }
    Ok(margin)
}

/// `[[obstacles]]`, in file order.
pub(super) fn obstacles(c: &Check<'_>, list: &[raw::Obstacle]) -> Result<Vec<Obstacle>> {
    list.iter()
        .enumerate()
        .map(|(i, o)| obstacle(c, &format!("obstacles[{i}]"), o))
        .collect::<Result<Vec<_>>>()
}

fn obstacle(c: &Check<'_>, p: &str, o: &raw::Obstacle) -> Result<Obstacle> {
    let center = c.point(&format!("{p}.center"), &o.center)?;
    match o.shape {
        raw::Shape::Circle => {
            let why = "by a circle (it has radius only)";
            c.unused(&format!("{p}.half_extents"), o.half_extents.is_some(), why)?;
            c.unused(&format!("{p}.angle"), o.angle.is_some(), why)?;
            let rf = format!("{p}.radius");
            let radius = match o.radius {
                Some(r) => c.within(&rf, c.positive(&rf, r)?, Bound::Length)?,
                None => return Err(c.err(&rf, "a circle needs its radius [m]")),
            };
            Ok(Obstacle::Circle { center, radius })
        }
        raw::Shape::Box => {
            c.unused(
                &format!("{p}.radius"),
                o.radius.is_some(),
                "by a box (it has half_extents)",
            )?;
            let hf = format!("{p}.half_extents");
            let half = match &o.half_extents {
                Some(h) => c.point(&hf, h)?,
                None => return Err(c.err(&hf, "a box needs half_extents = [hx, hy] [m]")),
            };
            for i in 0..2 {
                c.positive(&format!("{hf}[{i}]"), half[i])?;
            }
            let angle = c.within(&format!("{p}.angle"), o.angle.unwrap_or(0.0), Bound::Angle)?;
            Ok(Obstacle::Box {
                center,
                half_extents: half,
                angle,
            })
        }
    }
}
