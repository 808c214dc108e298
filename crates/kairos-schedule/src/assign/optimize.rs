//! Step 5 — the optimiser: the makespan-optimal timing of the fixed paths, bracketed by a
//! proven lower bound, anytime from the greedy's certified schedule.
//!
//! A task that starts at `S` with duration `T` is at `u` of its path at `S + u·T`
//! (EQUATIONS §5), so "this segment leaves its zone before that one enters it" is linear
//! in the starts and arrivals ([`zones`](super::zones)). With one binary per zone (who goes
//! first) the cell is a disjunctive linear program: the chain of each arm's tasks and
//! holds, `after`, sync (equal arrivals), deadlines, `T ≥ T_min` (the torque-limited
//! minimum), `A ≤` the longest run. Two branch-and-bound searches over the zones' orders
//! solve it, each node a linear program (microlp, in ticks):
//!
//! 1. **the safe model** (outer zones, one tick of slack for the rounding up to ticks):
//!    depth first, the less violated order first, pruned by the incumbent. Its leaves are
//!    rounded up to ticks (which keeps every difference constraint) and certified exactly
//!    as the greedy's schedule is — the sampled execution simulated, the timed clearance
//!    check, torques, joint limits — and only a certified one replaces the incumbent;
//! 2. **the relaxation** (inner zones, no slack, makespan only): best first; every
//!    truly collision-free schedule satisfies it, so the smallest open node is a lower
//!    bound on every schedule of these paths. Makespans are whole ticks, so a node whose
//!    bound rounds up to the incumbent's makespan is closed: when every node is, the
//!    incumbent is proven optimal.
//!
//! Both stop at the time limit or the stop flag (Ctrl-C) with what they have: the best
//! certified schedule and the bound proven so far.

use super::certify::{execute, verify};
use super::zones::{Segment, Zone, zones};
use super::{Choice, Placement, Prepared, ticks};
use crate::Path;
use crate::problem::{Problem, TaskRef};
use microlp::{ComparisonOp, OptimizationDirection, Solution, SolveOutcome, Variable};
use std::collections::BinaryHeap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Feasibility tolerance on the programs' rows \[ticks\].
const TOL: f64 = 1e-6;
/// Open nodes the relaxation's search keeps at most (each holds an LP's solution): past
/// it, the search stops as at the time limit, with the bound proven so far.
pub const MAX_OPEN_NODES: usize = 100_000;

/// How long the optimiser may search, and a flag that stops it early.
#[derive(Debug, Clone)]
pub struct OptimizeOptions {
    /// Wall-clock budget \[s\] (> 0).
    pub time_limit: f64,
    /// Set (by a Ctrl-C handler) to stop with the best schedule so far.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        Self {
            time_limit: DEFAULT_TIME_LIMIT,
            stop: None,
        }
    }
}

/// The optimiser's default wall-clock budget \[s\].
pub const DEFAULT_TIME_LIMIT: f64 = 10.0;

/// What the optimiser found and proved.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeReport {
    /// The best certified makespan \[s\] (never above the greedy's).
    pub makespan: f64,
    /// A proven lower bound on the makespan of every collision-free timing of these paths \[s\].
    pub lower_bound: f64,
    /// `(makespan − lower_bound) / makespan`.
    pub gap: f64,
    /// Whether the makespan is proven optimal: the lower bound, a whole number of ticks,
    /// reaches it.
    pub proven: bool,
    /// The greedy's makespan \[s\].
    pub greedy_makespan: f64,
    /// Branch-and-bound nodes solved (both searches).
    pub nodes: u64,
    /// Wall-clock time spent \[s\].
    pub seconds: f64,
    /// Whether the time limit or the stop flag ended the search.
    pub stopped: bool,
    /// Outer (safe) zones in the model.
    pub zones: usize,
    /// Leaves of the safe model the certification refused.
    pub refused: usize,
    /// The anytime curve: `(seconds, makespan, lower bound)` \[s\] at the start and at every
    /// improvement of either.
    pub progress: Vec<(f64, f64, f64)>,
}

/// A row `Σ c·x (op) rhs` over the program's variables.
#[derive(Debug, Clone)]
struct Row {
    terms: Vec<(usize, f64)>,
    op: ComparisonOp,
    rhs: f64,
}

impl Row {
    fn value(&self, x: &[f64]) -> f64 {
        self.terms.iter().map(|(v, c)| c * x[*v]).sum()
    }

    /// How far `x` is from meeting the row (0 when it does).
    fn violation(&self, x: &[f64]) -> f64 {
        let d = self.value(x) - self.rhs;
        match self.op {
            ComparisonOp::Le => d.max(0.0),
            ComparisonOp::Ge => (-d).max(0.0),
            ComparisonOp::Eq => d.abs(),
        }
    }
}

/// An affine time `Σ c·x`, `None` for ±∞ (a rest before time 0, a hold for ever).
type Time = Option<Vec<(usize, f64)>>;

/// Two orders of a zone, `None` for an impossible one.
#[derive(Debug, Clone)]
struct Choice2 {
    options: [Option<Row>; 2],
}

/// The variables: per task its start and arrival, then the makespan (ticks).
struct Vars {
    first: Vec<usize>,
    n_tasks: usize,
}

impl Vars {
    fn new(p: &Problem) -> Self {
        let mut first = Vec::with_capacity(p.arms.len());
        let mut n = 0;
        for arm in &p.arms {
            first.push(n);
            n += arm.tasks.len();
        }
        Self { first, n_tasks: n }
    }
    fn start(&self, a: usize, k: usize) -> usize {
        2 * (self.first[a] + k)
    }
    fn arrival(&self, a: usize, k: usize) -> usize {
        2 * (self.first[a] + k) + 1
    }
    fn makespan(&self) -> usize {
        2 * self.n_tasks
    }
    fn count(&self) -> usize {
        2 * self.n_tasks + 1
    }
}

fn row(terms: Vec<(usize, f64)>, op: ComparisonOp, rhs: f64) -> Row {
    // microlp refuses a row that repeats a variable: merge them.
    let mut merged: Vec<(usize, f64)> = Vec::with_capacity(terms.len());
    for (v, c) in terms {
        match merged.iter_mut().find(|(w, _)| *w == v) {
            Some(t) => t.1 += c,
            None => merged.push((v, c)),
        }
    }
    merged.retain(|(_, c)| *c != 0.0);
    Row {
        terms: merged,
        op,
        rhs,
    }
}

/// The rows every timing obeys, in ticks.
fn base_rows(p: &Problem, prep: &[Vec<Prepared>], v: &Vars) -> Vec<Row> {
    use ComparisonOp::{Eq, Ge, Le};
    let dt = p.dt;
    let mut rows = Vec::new();
    let mut sync: std::collections::BTreeMap<&str, usize> = Default::default();
    for (a, arm) in p.arms.iter().enumerate() {
        for (k, t) in arm.tasks.iter().enumerate() {
            let (s, e) = (v.start(a, k), v.arrival(a, k));
            let min = prep[a][k].min_ticks as f64;
            let op = if prep[a][k].fixed { Eq } else { Ge };
            rows.push(row(vec![(e, 1.0), (s, -1.0)], op, min));
            rows.push(row(
                vec![(s, 1.0)],
                Ge,
                t.start.map_or(0, |x| ticks(x, dt)) as f64,
            ));
            if k > 0 {
                let hold = ticks(arm.tasks[k - 1].hold, dt) as f64;
                rows.push(row(vec![(s, 1.0), (v.arrival(a, k - 1), -1.0)], Ge, hold));
            }
            for r in &t.after {
                rows.push(row(
                    vec![(s, 1.0), (v.arrival(r.arm, r.task), -1.0)],
                    Ge,
                    0.0,
                ));
            }
            if let Some(d) = t.deadline {
                rows.push(row(vec![(e, 1.0)], Le, (d / dt + 1e-9).floor()));
            }
            rows.push(row(vec![(e, 1.0)], Le, p.max_ticks as f64));
            rows.push(row(vec![(v.makespan(), 1.0), (e, -1.0)], Ge, 0.0));
            if let Some(label) = &t.sync {
                match sync.get(label.as_str()) {
                    Some(&other) => rows.push(row(vec![(e, 1.0), (other, -1.0)], Eq, 0.0)),
                    None => {
                        sync.insert(label, e);
                    }
                }
            }
        }
    }
    rows
}

/// When segment `seg` of arm `a` is at `u` (`lo` end of its zone) — `None` for ±∞.
fn time(p: &Problem, v: &Vars, a: usize, seg: Segment, u: f64, lo: bool) -> Time {
    let n = p.arms[a].tasks.len();
    match seg {
        Segment::Rest if lo => None,
        Segment::Rest => (n > 0).then(|| vec![(v.start(a, 0), 1.0)]),
        Segment::Move(k) => Some(vec![(v.start(a, k), 1.0 - u), (v.arrival(a, k), u)]),
        Segment::Hold(k) if lo => Some(vec![(v.arrival(a, k), 1.0)]),
        Segment::Hold(k) => (k + 1 < n).then(|| vec![(v.start(a, k + 1), 1.0)]),
    }
}

/// The two orders of a zone: "x leaves before y enters" and the reverse, `slack` ticks apart.
fn orders(p: &Problem, v: &Vars, z: &Zone, slack: f64) -> Choice2 {
    let (a, b) = z.arms;
    let x_lo = time(p, v, a, z.segments.0, z.u.0, true);
    let x_hi = time(p, v, a, z.segments.0, z.u.1, false);
    let y_lo = time(p, v, b, z.segments.1, z.v.0, true);
    let y_hi = time(p, v, b, z.segments.1, z.v.1, false);
    let first = |hi: &Time, lo: &Time| match (hi, lo) {
        (Some(h), Some(l)) => {
            let mut terms = h.clone();
            terms.extend(l.iter().map(|(v, c)| (*v, -c)));
            Some(row(terms, ComparisonOp::Le, -slack))
        }
        _ => None,
    };
    Choice2 {
        options: [first(&x_hi, &y_lo), first(&y_hi, &x_lo)],
    }
}

/// A program: its base problem's rows, the zones' orders, and its objective.
struct Program {
    vars: Vars,
    base: Vec<Row>,
    /// The first `rules` rows of `base` are the cell's rules (chain, holds, after, sync,
    /// deadlines, durations); the rest are zones with one possible order.
    rules: usize,
    choices: Vec<Choice2>,
    /// Weight of the sum of arrivals (0: the makespan only).
    tie: f64,
}

impl Program {
    /// `tie`: the makespan \[ticks\] of a schedule to beat, to weigh the sum of arrivals
    /// below one tick of makespan (`None`: the makespan only).
    fn new(
        p: &Problem,
        prep: &[Vec<Prepared>],
        zones: &[Zone],
        slack: f64,
        tie: Option<i64>,
    ) -> Self {
        let vars = Vars::new(p);
        let mut base = base_rows(p, prep, &vars);
        let rules = base.len();
        let mut choices = Vec::new();
        for z in zones {
            let c = orders(p, &vars, z, slack);
            match &c.options {
                [Some(_), Some(_)] => choices.push(c),
                [Some(r), None] | [None, Some(r)] => base.push(r.clone()),
                // Two segments that overlap for ever (start or final postures) are checked
                // before any timing; an outer zone there only means "within 25 % of the
                // margin", which the exact check certifies.
                [None, None] => {}
            }
        }
        // Every arrival of a schedule worth having is below the makespan to beat, so the
        // weighted sum stays under half a tick.
        let tie = tie.map_or(0.0, |m| {
            0.5 / (vars.n_tasks.max(1) as f64 * m.max(1) as f64)
        });
        Self {
            vars,
            base,
            rules,
            choices,
            tie,
        }
    }

    fn solve(&self) -> Result<(Solution, Vec<Variable>), Solved> {
        let mut lp = microlp::Problem::new(OptimizationDirection::Minimize);
        let mut xs = Vec::with_capacity(self.vars.count());
        for i in 0..self.vars.count() {
            let obj = if i == self.vars.makespan() {
                1.0
            } else if i % 2 == 1 {
                self.tie
            } else {
                0.0
            };
            xs.push(lp.add_var(obj, (0.0, f64::INFINITY)));
        }
        for r in &self.base {
            let expr: Vec<(Variable, f64)> = r.terms.iter().map(|(v, c)| (xs[*v], *c)).collect();
            lp.add_constraint(expr, r.op, r.rhs);
        }
        match lp.solve() {
            Ok(SolveOutcome::Solution(s)) => Ok((s, xs)),
            Err(microlp::Error::Infeasible) => Err(Solved::Infeasible),
            _ => Err(Solved::Failed),
        }
    }

    /// The zone whose two orders are both violated most, and by how much each is.
    fn most_violated(&self, x: &[f64]) -> Option<(usize, [f64; 2])> {
        let mut best: Option<(usize, [f64; 2], f64)> = None;
        for (i, c) in self.choices.iter().enumerate() {
            let viol = c
                .options
                .clone()
                .map(|o| o.map_or(f64::INFINITY, |r| r.violation(x)));
            let worst = viol[0].min(viol[1]);
            if worst > TOL && best.as_ref().is_none_or(|b| worst > b.2) {
                best = Some((i, viol, worst));
            }
        }
        best.map(|(i, v, _)| (i, v))
    }
}

/// One open node: its program's solution.
struct Node {
    bound: f64,
    solution: Solution,
}

impl PartialEq for Node {
    fn eq(&self, o: &Self) -> bool {
        self.bound == o.bound
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Node {
    // BinaryHeap is a max-heap: the smallest bound first.
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.bound.total_cmp(&self.bound)
    }
}

fn values(s: &Solution, xs: &[Variable]) -> Vec<f64> {
    xs.iter().map(|v| s.var_value(*v)).collect()
}

/// Why a program has no solution to branch on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Solved {
    /// Proven infeasible: the subtree holds no timing.
    Infeasible,
    /// The solver could not answer (numerics, a limit): the subtree is not closed.
    Failed,
}

/// The child of `s` with `r` added.
fn child(s: &Solution, r: &Row, xs: &[Variable]) -> Result<Solution, Solved> {
    let expr: Vec<(Variable, f64)> = r.terms.iter().map(|(v, c)| (xs[*v], *c)).collect();
    match s.clone().add_constraint(expr, r.op, r.rhs) {
        Ok(SolveOutcome::Solution(s)) => Ok(s),
        Err(microlp::Error::Infeasible) => Err(Solved::Infeasible),
        _ => Err(Solved::Failed),
    }
}

/// A certified schedule: its placement, the executed paths, and its objective
/// `(makespan, sum of arrivals)` in ticks.
pub(super) struct Incumbent {
    pub(super) placed: Placement,
    pub(super) paths: Option<Vec<Vec<Path>>>,
    key: (i64, i64),
}

impl Incumbent {
    pub(super) fn new(placed: Placement) -> Self {
        let key = key(&placed);
        Self {
            placed,
            paths: None,
            key,
        }
    }
}

fn key(placed: &Placement) -> (i64, i64) {
    let m = placed.values().map(|c| c.arrival).max().unwrap_or(0);
    (m, placed.values().map(|c| c.arrival).sum())
}

/// The placement of a program's solution, rounded up to ticks, if it keeps every rule of
/// the cell (`rules`; the zones are the certification's to judge).
fn round(
    p: &Problem,
    prep: &[Vec<Prepared>],
    v: &Vars,
    x: &[f64],
    rules: &[Row],
) -> Option<Placement> {
    let up = |t: f64| (t - 1e-7).ceil().max(0.0);
    let mut xr = x.to_vec();
    for i in 0..v.n_tasks * 2 {
        xr[i] = up(x[i]);
    }
    let mut placed = Placement::new();
    for (a, arm) in p.arms.iter().enumerate() {
        for k in 0..arm.tasks.len() {
            let (s, e) = (xr[v.start(a, k)], xr[v.arrival(a, k)]);
            if e - s < prep[a][k].min_ticks as f64 {
                return None;
            }
            placed.insert(
                TaskRef { arm: a, task: k },
                Choice {
                    start: s as i64,
                    arrival: e as i64,
                },
            );
        }
    }
    xr[v.makespan()] = (0..v.n_tasks).map(|t| xr[2 * t + 1]).fold(0.0, f64::max);
    rules
        .iter()
        .all(|r| r.violation(&xr) <= TOL)
        .then_some(placed)
}

struct Clock {
    began: Instant,
    limit: f64,
    stop: Option<Arc<AtomicBool>>,
}

impl Clock {
    fn over(&self, share: f64) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
            || self.began.elapsed().as_secs_f64() >= self.limit * share
    }
}

/// Improves on `greedy` (certified) within the options' budget; returns the best
/// certified schedule and what was proven.
pub(super) fn optimize(
    p: &Problem,
    prep: &[Vec<Prepared>],
    greedy: Placement,
    collision_free: f64,
    options: &OptimizeOptions,
) -> (Incumbent, OptimizeReport) {
    let clock = Clock {
        began: Instant::now(),
        limit: options.time_limit,
        stop: options.stop.clone(),
    };
    let dt = p.dt;
    let zones = zones(p, prep);
    let mut best = Incumbent::new(greedy);
    let greedy_makespan = best.key.0;
    let mut nodes = 0u64;
    let mut refused = 0usize;
    let mut stopped = false;
    let floor = (collision_free / dt).round();
    let mut progress = vec![(0.0, best.key.0 as f64 * dt, floor * dt)];
    let mut note = |m: i64, lb: f64, clock: &Clock| {
        progress.push((
            clock.began.elapsed().as_secs_f64(),
            m as f64 * dt,
            lb.max(floor) * dt,
        ));
    };

    // 1. The safe model, depth first.
    let safe = Program::new(p, prep, &zones.outer, 1.0, Some(best.key.0));
    if let Ok((root, xs)) = safe.solve() {
        let objective = |x: &[f64]| {
            x[safe.vars.makespan()]
                + safe.tie * (0..safe.vars.n_tasks).map(|t| x[2 * t + 1]).sum::<f64>()
        };
        let incumbent_objective = |k: (i64, i64)| k.0 as f64 + safe.tie * k.1 as f64;
        let mut stack = vec![root];
        while let Some(s) = stack.pop() {
            if clock.over(0.5) {
                stopped = true;
                break;
            }
            nodes += 1;
            let x = values(&s, &xs);
            if objective(&x) >= incumbent_objective(best.key) - TOL {
                continue;
            }
            match safe.most_violated(&x) {
                Some((i, viol)) => {
                    let mut kids: Vec<(f64, Solution)> = safe.choices[i]
                        .options
                        .iter()
                        .zip(viol)
                        .filter_map(|(o, v)| Some((v, child(&s, o.as_ref()?, &xs).ok()?)))
                        .collect();
                    // the less violated order is explored first (pushed last)
                    kids.sort_by(|a, b| b.0.total_cmp(&a.0));
                    stack.extend(kids.into_iter().map(|(_, s)| s));
                }
                None => {
                    let Some(placed) = round(p, prep, &safe.vars, &x, &safe.base[..safe.rules])
                    else {
                        refused += 1;
                        continue;
                    };
                    let k = key(&placed);
                    if k >= best.key {
                        continue;
                    }
                    match certified(p, &placed) {
                        Some(paths) => {
                            best = Incumbent {
                                placed,
                                paths: Some(paths),
                                key: k,
                            };
                            note(k.0, floor, &clock);
                        }
                        None => refused += 1,
                    }
                }
            }
        }
    }

    // 2. The relaxation, best first; closed where it cannot beat the incumbent by a tick.
    let relax = Program::new(p, prep, &zones.inner, 0.0, None);
    let bound;
    // The smallest bound of a node the solver could not split: no proof below it.
    let mut unresolved = f64::INFINITY;
    if let Ok((root, xs)) = relax.solve() {
        let m = relax.vars.makespan();
        let mut heap = BinaryHeap::new();
        let mut shown = floor;
        heap.push(Node {
            bound: root.var_value(xs[m]),
            solution: root,
        });
        loop {
            let Some(node) = heap.pop() else {
                // every node closed: nothing beats the incumbent
                bound = best.key.0 as f64;
                break;
            };
            let lb = (node.bound - TOL).ceil();
            if lb >= best.key.0 as f64 {
                bound = best.key.0 as f64;
                break;
            }
            if clock.over(1.0) || heap.len() >= MAX_OPEN_NODES {
                stopped = true;
                bound = lb;
                break;
            }
            if lb > shown {
                shown = lb;
                note(best.key.0, lb, &clock);
            }
            nodes += 1;
            let x = values(&node.solution, &xs);
            match relax.most_violated(&x) {
                Some((i, _)) => {
                    for o in relax.choices[i].options.iter().flatten() {
                        match child(&node.solution, o, &xs) {
                            Ok(s) => heap.push(Node {
                                bound: s.var_value(xs[m]),
                                solution: s,
                            }),
                            Err(Solved::Infeasible) => {}
                            Err(Solved::Failed) => unresolved = unresolved.min(lb),
                        }
                    }
                }
                None => {
                    // The relaxation's optimum: no schedule of these paths is shorter. If
                    // it is certified itself, it is the optimum.
                    bound = lb;
                    if let Some(placed) =
                        round(p, prep, &relax.vars, &x, &relax.base[..relax.rules])
                    {
                        let k = key(&placed);
                        if k < best.key
                            && let Some(paths) = certified(p, &placed)
                        {
                            best = Incumbent {
                                placed,
                                paths: Some(paths),
                                key: k,
                            };
                        }
                    }
                    break;
                }
            }
        }
    } else {
        // (a relaxation of a cell the greedy scheduled is feasible; numerics aside)
        bound = floor;
    }
    let makespan = best.key.0 as f64 * dt;
    let proven_ticks = bound.min(unresolved).max(floor).min(best.key.0 as f64);
    note(best.key.0, proven_ticks, &clock);
    let lower_bound = proven_ticks * dt;
    let gap = if makespan > 0.0 {
        (makespan - lower_bound) / makespan
    } else {
        0.0
    };
    let report = OptimizeReport {
        makespan,
        lower_bound,
        gap,
        proven: proven_ticks >= best.key.0 as f64,
        greedy_makespan: greedy_makespan as f64 * dt,
        nodes,
        seconds: clock.began.elapsed().as_secs_f64(),
        stopped,
        zones: zones.outer.len(),
        refused,
        progress,
    };
    (best, report)
}

/// The executed paths of `placed`, if its execution is certified.
fn certified(p: &Problem, placed: &Placement) -> Option<Vec<Vec<Path>>> {
    let executed = execute(p, placed)
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .ok()?;
    verify(p, &executed, placed).ok()?;
    Some(executed)
}
