//! Keeping the deadline: how much work the next live tick may do. Pure (the caller passes the
//! wall time): fed each tick's compute, it says the members and horizon of the next rollout.
//!
//! The daemon sheds in a fixed order: the rollout's members halve down to `[shed] min_members`,
//! then its horizon halves down to `min_horizon_s`. What decides is the *demand*: the share of
//! the wall clock the ticks would need at the rate the data arrive, the mean compute of the
//! ticks over the last `window_s` times the ticks due per wall second (data time advanced
//! over wall time passed as the ship states arrive, divided by the tick period). At real time
//! on a quiet computer it is
//! the compute over the period; fed at 4x real time, four times that. Above `busy`, the
//! daemon goes at once to the least shed level whose demand, scaled by its work (members times
//! horizon steps: the rollout dominates a tick), is within `busy`; once the demand of a level
//! with more work would have stayed within four fifths of `busy` for `restore_after_s`, it goes
//! back up to it. After each change the next decision waits for three ticks measured at the
//! new level (one, for a demand over twice `busy`). A tick overtaken by the next (the daemon behind its data clock: a backlog from
//! before the last change, a stall) runs at the least work there is ([`Shedder::floor`]), so
//! the backlog clears at once without a level shed for it.
//!
//! The live ensemble always steps every member, so a restored level forecasts at once as the
//! unshed daemon would (the rollout of the first members is exactly their part of the whole:
//! [`shipcast_core::model::ensemble::EnsembleState::first`]). Lockstep never sheds: a replay's
//! forecasts do not depend on the computer's speed.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::tick::Work;

/// `[shed]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShedSection {
    /// Shed work to keep the deadline (live clock only). Default true.
    pub enabled: bool,
    /// Share of the wall clock the ticks may take before a level is shed. Default 0.7.
    pub busy: f64,
    /// Wall seconds over which `busy` is measured. Default 2.
    pub window_s: f64,
    /// Wall seconds of calm before a level is restored. Default 10.
    pub restore_after_s: f64,
    /// Fewest members a rollout is shed to. Default 8.
    pub min_members: usize,
    /// Start at the least work and climb to what is measured to fit ([`Shedder::cold`]).
    /// Default true; false starts at the configured work, whose first tick may then outlast
    /// the inputs' buffer on a slow computer.
    pub cold_start: bool,
    /// Shortest horizon a rollout is shed to (s). Default 15.
    pub min_horizon_s: f64,
}

impl Default for ShedSection {
    fn default() -> Self {
        Self {
            enabled: true,
            busy: 0.7,
            window_s: 2.0,
            restore_after_s: 10.0,
            min_members: 8,
            min_horizon_s: 15.0,
            cold_start: true,
        }
    }
}

/// A change of level, for the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Change {
    pub from: Work,
    pub to: Work,
    /// The demand that decided it (share of the wall clock).
    pub demand: f64,
}

/// The levels of work and where the daemon is among them.
#[derive(Debug, Clone)]
pub struct Shedder {
    levels: Vec<Work>,
    level: usize,
    busy: f64,
    window_s: f64,
    restore_after_s: f64,
    /// The tick period (s of data time).
    dt: f64,
    /// The ticks' compute since the last change (the newest [`COMPUTES`]).
    computes: VecDeque<f64>,
    /// (wall time, the data clock then) as the ship states arrive, the last `window_s`.
    arrivals: VecDeque<(f64, f64)>,
    /// The level to restore and since when its demand has been calm.
    calm: Option<(usize, f64)>,
}

/// Ticks whose compute is averaged; a decision needs [`MIN_TICKS`] of them at the level.
const COMPUTES: usize = 16;
const MIN_TICKS: usize = 3;

fn work_of(w: Work) -> f64 {
    (w.members * w.horizon.max(1)) as f64
}

impl Shedder {
    /// The levels from `full` (the configured members and horizon steps) down to the floor;
    /// `dt` the model's step (s), for `min_horizon_s` and the tick rate.
    pub fn new(full: Work, s: &ShedSection, dt: f64) -> Self {
        let min_members = s.min_members.clamp(1, full.members.max(1));
        let min_horizon = ((s.min_horizon_s / dt).ceil() as usize).min(full.horizon);
        let mut levels = vec![full];
        let mut w = full;
        while w.members > min_members {
            w.members = (w.members / 2).max(min_members);
            levels.push(w);
        }
        while w.horizon > min_horizon {
            w.horizon = (w.horizon / 2).max(min_horizon);
            levels.push(w);
        }
        Self {
            levels,
            level: 0,
            busy: s.busy,
            window_s: s.window_s,
            restore_after_s: s.restore_after_s,
            dt,
            computes: VecDeque::with_capacity(COMPUTES),
            arrivals: VecDeque::new(),
            calm: None,
        }
    }

    /// The same levels, starting at the floor: how a live daemon starts. A tick's cost is not
    /// known until one has run, and one tick at full work can outlast the inputs' buffer
    /// ([`shipcast_msg::SUBSCRIBER_BUFFER`] states): 64 members and 120 steps take 2.5 s a tick
    /// on a 2-core EPYC (the test build), which at 4x real time is 20 ship states, and the
    /// 17th is lost. From the floor the work climbs, as ever, to the most that has been
    /// measured to stay calm for `restore_after_s`.
    pub fn cold(mut self) -> Self {
        self.level = self.levels.len() - 1;
        self
    }

    /// The work the next tick may do.
    pub fn work(&self) -> Work {
        self.levels[self.level]
    }

    /// The least work there is (what an overtaken tick does).
    pub fn floor(&self) -> Work {
        self.levels[self.levels.len() - 1]
    }

    /// Whether the next tick does less than configured.
    pub fn shedding(&self) -> bool {
        self.level > 0
    }

    /// Every level, the configured work first.
    pub fn levels(&self) -> &[Work] {
        &self.levels
    }

    /// Ship states arrived: the data clock is at `data_t` at wall time `now` (s).
    pub fn arrived(&mut self, now: f64, data_t: f64) {
        self.arrivals.push_back((now, data_t));
        while self
            .arrivals
            .front()
            .is_some_and(|a| now - a.0 > self.window_s)
        {
            self.arrivals.pop_front();
        }
    }

    /// Data seconds per wall second over the window before wall time `now` (none until the
    /// arrivals in it span a quarter of a second: none either once they have stopped).
    fn rate(&self, now: f64) -> Option<f64> {
        let recent = |a: &&(f64, f64)| now - a.0 <= self.window_s;
        let first = self.arrivals.iter().find(recent)?;
        let last = self.arrivals.back().filter(recent)?;
        let wall = last.0 - first.0;
        (wall >= 0.25).then(|| ((last.1 - first.1) / wall).max(0.0))
    }

    /// The demand at wall time `now`: the share of the wall clock the ticks need at the rate
    /// the data arrive, from the ticks at the current level (0 until known, and once the data
    /// have stopped coming for `window_s`).
    pub fn demand(&self, now: f64) -> f64 {
        let (Some(rate), false) = (self.rate(now), self.computes.is_empty()) else {
            return 0.0;
        };
        let mean = self.computes.iter().sum::<f64>() / self.computes.len() as f64;
        mean * rate / self.dt
    }

    fn change(&mut self, to: usize, demand: f64) -> Option<Change> {
        if to == self.level {
            return None;
        }
        let from = self.work();
        self.level = to;
        self.calm = None;
        self.computes.clear();
        Some(Change {
            from,
            to: self.work(),
            demand,
        })
    }

    /// A tick that computed for `compute` s ended at wall time `now` (s): the change of level
    /// it decides, if any.
    pub fn note(&mut self, now: f64, compute: f64) -> Option<Change> {
        if self.computes.len() == COMPUTES {
            self.computes.pop_front();
        }
        self.computes.push_back(compute);
        // Nothing to decide until the arrivals give a rate.
        self.rate(now)?;
        let demand = self.demand(now);
        // Three ticks measure a level; one is enough for an overload beyond doubt (twice
        // `busy`): waiting two more ticks of it would fill the inputs' buffers.
        if self.computes.len() < MIN_TICKS && demand <= 2.0 * self.busy {
            return None;
        }
        let here = work_of(self.work());
        let at = |l: &Work| demand * work_of(*l) / here;
        if demand > self.busy {
            // The least shed level that fits, else the floor.
            let to = (self.level..self.levels.len())
                .find(|&l| at(&self.levels[l]) <= self.busy)
                .unwrap_or(self.levels.len() - 1);
            return self.change(to, demand);
        }
        // The most work that would stay calm, restored after restore_after_s.
        let up = (0..self.level).find(|&l| at(&self.levels[l]) <= 0.8 * self.busy);
        match (up, self.calm) {
            (None, _) => self.calm = None,
            (Some(l), Some((c, since))) if c <= l => {
                if now - since >= self.restore_after_s {
                    return self.change(l, demand);
                }
            }
            (Some(l), _) => self.calm = Some((l, now)),
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shedder() -> Shedder {
        Shedder::new(
            Work {
                members: 64,
                horizon: 120,
            },
            &ShedSection::default(),
            0.5,
        )
    }

    #[test]
    fn members_halve_first_then_the_horizon() {
        let s = shedder();
        let levels: Vec<(usize, usize)> =
            s.levels().iter().map(|w| (w.members, w.horizon)).collect();
        assert_eq!(
            levels,
            [(64, 120), (32, 120), (16, 120), (8, 120), (8, 60), (8, 30)]
        );
        assert_eq!(
            s.floor(),
            Work {
                members: 8,
                horizon: 30
            }
        );
        // Nothing to shed below the floor: a small configuration is its own floor.
        let small = Shedder::new(
            Work {
                members: 4,
                horizon: 20,
            },
            &ShedSection::default(),
            0.5,
        );
        assert_eq!(small.levels().len(), 1);
    }

    #[test]
    fn a_cold_start_runs_at_the_floor_and_climbs_to_what_fits() {
        // 0.5 ms per member and step: 64 x 120 would be 3.8 s a tick. At real time (a tick
        // every 0.5 s) the floor, 8 x 30, needs 0.24 of the wall clock; 8 x 120 would need
        // 0.96; 8 x 60, 0.48, is the most within four fifths of `busy` (0.56).
        let mut s = shedder().cold();
        assert_eq!(s.work(), s.floor());
        assert!(s.shedding());
        let cost = |w: Work| 5e-4 * (w.members * w.horizon) as f64;
        let mut clock = (0.0, 0.0);
        let changes = drive(&mut s, &mut clock, 1.0, 40, &cost);
        assert_eq!(
            s.work(),
            Work {
                members: 8,
                horizon: 60
            },
            "{changes:?}"
        );
        // Never above what fits: the first change is the climb, after the calm.
        assert_eq!(changes.len(), 1, "{changes:?}");
        assert!(changes[0].demand <= 0.7);
    }

    /// Runs ticks whose compute is `cost(work)` against data arriving at `rate` times real
    /// time (a state every 0.5 s of data time), for `ticks` ticks; the changes.
    fn drive(
        s: &mut Shedder,
        clock: &mut (f64, f64),
        rate: f64,
        ticks: usize,
        cost: &dyn Fn(Work) -> f64,
    ) -> Vec<Change> {
        let mut changes = Vec::new();
        for _ in 0..ticks {
            let c = cost(s.work());
            // A tick's wall time: its compute, or the wait for the next state.
            let wall = c.max(0.5 / rate);
            clock.0 += wall;
            clock.1 += rate * wall;
            s.arrived(clock.0, clock.1);
            changes.extend(s.note(clock.0, c));
        }
        changes
    }

    /// Data at 4x real time (a tick due every 125 ms of wall time), a tick costing 250 ms at
    /// 64 members, the cost proportional to the members: the shedder goes straight to where
    /// the ticks fit (16 members, 62 ms of each 125), stays, and comes back up once the data
    /// come at real time again.
    #[test]
    fn an_overload_is_shed_until_the_ticks_fit_and_restored_when_it_goes() {
        let mut s = shedder();
        let mut clock = (0.0, 0.0);
        let members = |w: Work| 0.25 * w.members as f64 / 64.0;
        let changes = drive(&mut s, &mut clock, 4.0, 400, &members);
        assert_eq!(s.work().members, 16, "{changes:?}");
        assert_eq!(changes.len(), 1, "at once, and no flapping: {changes:?}");
        assert!(
            (changes[0].demand - 2.0).abs() < 0.05,
            "250 ms x 4 / 0.5 s: {changes:?}"
        );
        assert!(
            (s.demand(clock.0) - 0.5).abs() < 0.01,
            "{}",
            s.demand(clock.0)
        );
        // The data stop: the demand is not the last window's forever.
        assert_eq!(s.demand(clock.0 + 2.5), 0.0);
        // Real time again (2 Hz): back to 64 members.
        drive(&mut s, &mut clock, 1.0, 200, &members);
        assert_eq!(s.work().members, 64);
        assert!(!s.shedding());
        // Ten times real time with 0.25 s at 64 members: demand 5; 8 members (an eighth:
        // 0.63) is the first level that fits; with 0.5 s at 64 members (demand 10), 8 members
        // and 60 steps (10/16).
        let work =
            |full: f64| move |w: Work| full * (w.members * w.horizon) as f64 / (64.0 * 120.0);
        drive(&mut s, &mut clock, 10.0, 100, &work(0.25));
        assert_eq!(
            s.work(),
            Work {
                members: 8,
                horizon: 120
            }
        );
        let mut s = shedder();
        drive(&mut s, &mut clock, 10.0, 100, &work(0.5));
        assert_eq!(
            s.work(),
            Work {
                members: 8,
                horizon: 60
            }
        );
    }
}
