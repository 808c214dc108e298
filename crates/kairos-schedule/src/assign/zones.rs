//! Step 5a — conflict zones: where, in the normalised times of two arms' segments, their
//! bodies can come within the margin.
//!
//! Every arm's timeline is a chain of segments: at rest in `q0` until its first start,
//! moving along task `k`'s path (`q(t) = Q((t − S)/T)`), holding task `k`'s arrival
//! posture until the next start (for ever after the last). Two segments of two arms are
//! sampled on a grid over their normalised times (`u` of a motion, nothing of a hold)
//! with a Lipschitz bound on each cell: the clearance moves by at most the link-point
//! speed per unit `u` times the distance in `u` (`Path::point_speed_between`), so a cell
//! is *possibly* within the margin when its centre's clearance less that bound is below
//! [`OUTER_FACTOR`] × margin, and *certainly* within it when the centre's clearance plus
//! the bound is below the margin.
//!
//! The possible cells are covered by **outer** boxes — strips [`STRIP`] cells wide along
//! `u`, each as tall along `v` as a run of cells possible in any of its columns: a timing
//! whose time intervals in the two segments' boxes are disjoint, box by box, keeps the
//! clearance above `OUTER_FACTOR × margin` — so the outer model is safe. The same strips
//! over the runs of cells certain in every column give **inner** boxes: any timing whose
//! intervals overlap in one of them puts both arms inside it at once, within the margin —
//! so the inner model is a relaxation, and its
//! optimum a lower bound. The time a motion spends in `[u_in, u_out]` is
//! `[S + u_in·T, S + u_out·T]`: both conditions are linear in the starts and durations.

use super::Prepared;
use crate::problem::Problem;
use kairos_geometry::{ArmShape, arm_arm};
use kairos_model::JVec;
use rayon::prelude::*;

/// Outer zones hold the clearance above this many margins: the timed check certifies a
/// clearance only 10 % above the margin, and the sampled execution of another timing
/// moves the path by a little more.
pub const OUTER_FACTOR: f64 = 1.25;
/// Grid cells per unit of normalised time.
pub const GRID: usize = 256;
/// Fine cells per coarse cell (per axis): a coarse cell far from the margin settles its
/// fine cells without sampling them.
const COARSE: usize = 16;
/// Zones are cut into strips this many cells wide along `u`: each strip's box is only as
/// tall as the region within it.
const STRIP: usize = 8;

/// A segment of an arm's timeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Segment {
    /// At rest in `q0` before the first task.
    Rest,
    /// Moving along task `k`'s path.
    Move(usize),
    /// Holding task `k`'s arrival posture until the next task (for ever after the last).
    Hold(usize),
}

/// Where two segments of two arms may not be at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zone {
    /// The two arms (`arms.0 < arms.1`).
    pub arms: (usize, usize),
    /// Their segments.
    pub segments: (Segment, Segment),
    /// The normalised-time range of each (a hold's is `[0, 1]`: all of it).
    pub u: (f64, f64),
    /// The other segment's range.
    pub v: (f64, f64),
    /// Smallest sampled clearance inside \[m\].
    pub clearance: f64,
}

/// The outer (safe) and inner (relaxation) zones of a cell.
#[derive(Debug, Clone, Default)]
pub struct Zones {
    /// Outer boxes: disjoint times in each keep the clearance.
    pub outer: Vec<Zone>,
    /// Inner boxes: overlapping times in any one break the margin.
    pub inner: Vec<Zone>,
}

/// A segment sampled for the grid: its shapes at cell centres and its speed bound per cell.
struct Sampled {
    segment: Segment,
    shapes: Vec<ArmShape>,
    /// Link-point speed per unit `u` over each cell (0 for a hold).
    speed: Vec<f64>,
}

fn sample(p: &Problem, prep: &[Vec<Prepared>], a: usize) -> Vec<Sampled> {
    let arm = &p.arms[a].arm;
    let still = |segment: Segment, q: JVec| Sampled {
        segment,
        shapes: vec![ArmShape::new(arm, &q)],
        speed: vec![0.0],
    };
    let mut out = vec![still(Segment::Rest, p.arms[a].q0)];
    for (k, pr) in prep[a].iter().enumerate() {
        let h = 1.0 / GRID as f64;
        out.push(Sampled {
            segment: Segment::Move(k),
            shapes: (0..GRID)
                .map(|i| ArmShape::new(arm, &pr.path.posture((i as f64 + 0.5) * h)))
                .collect(),
            speed: (0..GRID)
                .map(|i| {
                    pr.path
                        .point_speed_between(i as f64 * h, (i + 1) as f64 * h)
                })
                .collect(),
        });
        out.push(still(Segment::Hold(k), pr.path.end()));
    }
    out
}

/// The zones of every pair of segments of every pair of arms that can reach each other.
pub(super) fn zones(p: &Problem, prep: &[Vec<Prepared>]) -> Zones {
    let sampled: Vec<Vec<Sampled>> = (0..p.arms.len()).map(|a| sample(p, prep, a)).collect();
    let mut jobs = Vec::new();
    for a in 0..p.arms.len() {
        for b in a + 1..p.arms.len() {
            if !super::search::within_reach(p, a, b) {
                continue;
            }
            for x in 0..sampled[a].len() {
                for y in 0..sampled[b].len() {
                    jobs.push((a, b, x, y));
                }
            }
        }
    }
    let found: Vec<Zones> = jobs
        .par_iter()
        .map(|&(a, b, x, y)| pair(p.margin, (a, b), &sampled[a][x], &sampled[b][y]))
        .collect();
    let mut all = Zones::default();
    for z in found {
        all.outer.extend(z.outer);
        all.inner.extend(z.inner);
    }
    all
}

/// One cell's classification.
#[derive(Debug, Clone, Copy)]
struct Cell {
    possible: bool,
    certain: bool,
    clearance: f64,
}

fn pair(margin: f64, arms: (usize, usize), x: &Sampled, y: &Sampled) -> Zones {
    let (nu, nv) = (x.shapes.len(), y.shapes.len());
    let h = 1.0 / GRID as f64;
    let outer = OUTER_FACTOR * margin;
    let mut cells = vec![
        Cell {
            possible: false,
            certain: false,
            clearance: f64::INFINITY,
        };
        nu * nv
    ];
    let classify = |i: usize, j: usize, half_u: f64, half_v: f64, su: f64, sv: f64| {
        let d = arm_arm(&x.shapes[i], &y.shapes[j]).distance;
        let r = su * half_u + sv * half_v;
        (d, d - r < outer, d + r < margin)
    };
    let cu = if nu > 1 { COARSE } else { 1 };
    let cv = if nv > 1 { COARSE } else { 1 };
    let mut any = false;
    for i0 in (0..nu).step_by(cu) {
        let i1 = (i0 + cu).min(nu);
        let su = x.speed[i0..i1].iter().fold(0.0_f64, |m, v| m.max(*v));
        for j0 in (0..nv).step_by(cv) {
            let j1 = (j0 + cv).min(nv);
            let sv = y.speed[j0..j1].iter().fold(0.0_f64, |m, v| m.max(*v));
            // The centre sample and the farthest edge of the coarse cell from it.
            let (ic, jc) = (i0 + (i1 - i0) / 2, j0 + (j1 - j0) / 2);
            let half_u = if nu > 1 {
                (ic - i0) as f64 * h + h / 2.0
            } else {
                0.0
            };
            let half_v = if nv > 1 {
                (jc - j0) as f64 * h + h / 2.0
            } else {
                0.0
            };
            let (d, possible, certain) = classify(ic, jc, half_u, half_v, su, sv);
            if !possible {
                continue;
            }
            for i in i0..i1 {
                for j in j0..j1 {
                    let c = &mut cells[i * nv + j];
                    if certain {
                        *c = Cell {
                            possible: true,
                            certain: true,
                            clearance: d,
                        };
                        continue;
                    }
                    let hu = if nu > 1 { h / 2.0 } else { 0.0 };
                    let hv = if nv > 1 { h / 2.0 } else { 0.0 };
                    let (d, possible, certain) = classify(i, j, hu, hv, x.speed[i], y.speed[j]);
                    *c = Cell {
                        possible,
                        certain,
                        clearance: d,
                    };
                }
            }
            any = true;
        }
    }
    let mut out = Zones::default();
    if !any {
        return out;
    }
    let span = |lo: usize, hi: usize, n: usize| {
        if n > 1 {
            (lo as f64 * h, (hi + 1) as f64 * h)
        } else {
            (0.0, 1.0)
        }
    };
    let zone = |(i0, i1, j0, j1): (usize, usize, usize, usize), clearance: f64| Zone {
        arms,
        segments: (x.segment, y.segment),
        u: span(i0, i1, nu),
        v: span(j0, j1, nv),
        clearance,
    };
    // Along u in strips of STRIP cells (all of u when the other segment holds still), the
    // runs along v of cells possible in any column of the strip (outer) or certain in
    // every one (inner).
    let strip = if nv > 1 { STRIP } else { nu };
    for s0 in (0..nu).step_by(strip) {
        let s1 = (s0 + strip).min(nu) - 1;
        let cell = |i: usize, j: usize| &cells[i * nv + j];
        if nv > 1 {
            let any = |j: usize| (s0..=s1).any(|i| cell(i, j).possible);
            let all = |j: usize| (s0..=s1).all(|i| cell(i, j).certain);
            let least = |j0: usize, j1: usize| {
                (s0..=s1)
                    .flat_map(|i| (j0..=j1).map(move |j| (i, j)))
                    .map(|(i, j)| cell(i, j).clearance)
                    .fold(f64::INFINITY, f64::min)
            };
            for (j0, j1) in runs(nv, any) {
                out.outer.push(zone((s0, s1, j0, j1), least(j0, j1)));
            }
            for (j0, j1) in runs(nv, all) {
                out.inner.push(zone((s0, s1, j0, j1), least(j0, j1)));
            }
        } else {
            // the other segment holds still: runs along u
            let least = |i0: usize, i1: usize| {
                (i0..=i1)
                    .map(|k| cell(k, 0).clearance)
                    .fold(f64::INFINITY, f64::min)
            };
            for (i0, i1) in runs(nu, |i| cell(i, 0).possible) {
                out.outer.push(zone((i0, i1, 0, 0), least(i0, i1)));
            }
            for (i0, i1) in runs(nu, |i| cell(i, 0).certain) {
                out.inner.push(zone((i0, i1, 0, 0), least(i0, i1)));
            }
            break;
        }
    }
    out
}

/// The maximal runs `(first, last)` of indices `0..n` where `inside` holds.
fn runs(n: usize, inside: impl Fn(usize) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        if inside(i) {
            let first = i;
            while i + 1 < n && inside(i + 1) {
                i += 1;
            }
            out.push((first, i));
        }
        i += 1;
    }
    out
}
