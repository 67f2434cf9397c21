//! The study's entries of one scenario, looked up by frame, probes and runs: what the claims
//! and the report's figures and tables read.

use super::ModelEntry;
use shipcast_core::frame::FrameMode;

/// The entries of one scenario, looked up by frame, probes and runs.
pub struct View<'a> {
    pub(super) name: String,
    pub(super) entries: Vec<&'a ModelEntry>,
}

impl<'a> View<'a> {
    pub(super) fn get(
        &self,
        frame: FrameMode,
        probes: usize,
        runs: usize,
    ) -> Option<&'a ModelEntry> {
        self.entries
            .iter()
            .copied()
            .find(|e| e.frame == frame && e.probes == probes && e.runs == runs)
    }

    pub(super) fn dofs(&self) -> Option<&'a crate::eval::Dofs> {
        self.entries.first().map(|e| &e.dofs)
    }

    /// Median L2 of DoF `d` (LSTM, or FIR with `fir`).
    pub(super) fn l2(
        &self,
        frame: FrameMode,
        probes: usize,
        runs: usize,
        d: usize,
        fir: bool,
    ) -> Option<f64> {
        self.get(frame, probes, runs).and_then(|e| {
            let v = if fir { &e.fir } else { &e.lstm };
            v.get(d).map(|x| x.l2.median)
        })
    }
}
