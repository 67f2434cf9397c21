//! Recovery of an unfinished voyage ([`recover`], behind `shipcast recover`): a complete copy
//! with every message up to the last complete record, and the count kept per channel.

use std::fmt;
use std::path::{Path, PathBuf};

use super::*;

/// What [`recover`] kept.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovered {
    /// The complete file written.
    pub output: PathBuf,
    /// Messages kept per known channel, in [`CHANNELS`] then [`OPTIONAL_CHANNELS`] order.
    pub messages: Vec<(String, u64)>,
    /// Data time of the last message kept (s), if any.
    pub last_t: Option<f64>,
    /// Where and why the input stopped being readable; `None` if it was complete.
    pub damage: Option<String>,
    /// Messages on channels this build does not know (not kept).
    pub unknown_messages: u64,
}

impl Recovered {
    /// Messages kept on every channel.
    pub fn total(&self) -> u64 {
        self.messages.iter().map(|(_, n)| n).sum()
    }
}

impl fmt::Display for Recovered {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: kept {} messages (",
            self.output.display(),
            self.total()
        )?;
        let parts: Vec<String> = self
            .messages
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|(t, n)| format!("{t} {n}"))
            .collect();
        write!(f, "{})", parts.join(", "))?;
        if let Some(t) = self.last_t {
            write!(f, " up to t = {t} s")?;
        }
        match &self.damage {
            Some(d) => write!(f, "; the input stopped there: {d}")?,
            None => write!(f, "; the input was complete")?,
        }
        if self.unknown_messages > 0 {
            write!(
                f,
                "; {} messages on unknown channels not kept",
                self.unknown_messages
            )?;
        }
        Ok(())
    }
}

/// Why [`recover`] failed.
#[derive(Debug, thiserror::Error)]
pub enum RecoverError {
    /// Nothing readable: not MCAP, not a shipcast voyage, its metadata lost, a bad message.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The output could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The output would overwrite the input.
    #[error("{0}: the output must be another file than the input")]
    SameFile(PathBuf),
}

/// Writes a complete voyage at `output` (its summary, indexes and end magic) with every
/// message of `input` up to the last complete record, as `mcap recover` does for a file left
/// unfinished by `kill -9`, a power cut or a full disk. Messages are written in data-time order
/// (at equal times: wave field, wave record, wave scan, ship state, forecast, operability, status, as the daemon
/// records them) with the input's metadata. Fails if nothing can be kept (see
/// [`RecoverError`]); the input is never modified.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, RecoverError> {
    let same = std::fs::canonicalize(input)
        .ok()
        .is_some_and(|a| std::fs::canonicalize(output).ok().is_some_and(|b| a == b));
    if same || input == output {
        return Err(RecoverError::SameFile(output.to_path_buf()));
    }
    let v = Voyage::read_with(input, ReadOptions { recover: true })?;
    let known: u64 = [
        v.ship_states.len(),
        v.wave_fields.len(),
        v.forecasts.len(),
        v.statuses.len(),
        v.operabilities.len(),
        v.wave_records.len(),
        v.wave_scans.len(),
    ]
    .iter()
    .map(|n| *n as u64)
    .sum();
    let unknown_messages = v
        .channels
        .iter()
        .map(|c| c.messages)
        .sum::<u64>()
        .saturating_sub(known);
    // One merged, time-ordered stream: (t, rank at equal t, channel, index).
    let mut order: Vec<(f64, u8, usize)> = Vec::with_capacity(known as usize);
    order.extend(v.wave_fields.iter().enumerate().map(|(i, m)| (m.t, 0, i)));
    order.extend(v.wave_records.iter().enumerate().map(|(i, m)| (m.t, 1, i)));
    order.extend(v.wave_scans.iter().enumerate().map(|(i, m)| (m.t, 2, i)));
    order.extend(v.ship_states.iter().enumerate().map(|(i, m)| (m.t, 3, i)));
    order.extend(v.forecasts.iter().enumerate().map(|(i, m)| (m.t, 4, i)));
    order.extend(v.operabilities.iter().enumerate().map(|(i, m)| (m.t, 5, i)));
    order.extend(v.statuses.iter().enumerate().map(|(i, m)| (m.t, 6, i)));
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut w = VoyageWriter::create(output, &v.metadata)?;
    for (_, rank, i) in &order {
        match rank {
            0 => w.write_wave_field(&v.wave_fields[*i])?,
            1 => w.write_wave_record(&v.wave_records[*i])?,
            2 => w.write_wave_scan(&v.wave_scans[*i])?,
            3 => w.write_ship_state(&v.ship_states[*i])?,
            4 => w.write_forecast(&v.forecasts[*i])?,
            5 => w.write_operability(&v.operabilities[*i])?,
            _ => w.write_status(&v.statuses[*i])?,
        }
    }
    w.finish()?;
    let messages = vec![
        (SHIP_STATE_TOPIC.to_owned(), v.ship_states.len() as u64),
        (WAVE_FIELD_TOPIC.to_owned(), v.wave_fields.len() as u64),
        (FORECAST_TOPIC.to_owned(), v.forecasts.len() as u64),
        (STATUS_TOPIC.to_owned(), v.statuses.len() as u64),
        (OPERABILITY_TOPIC.to_owned(), v.operabilities.len() as u64),
        (WAVE_RECORD_TOPIC.to_owned(), v.wave_records.len() as u64),
        (WAVE_SCAN_TOPIC.to_owned(), v.wave_scans.len() as u64),
    ];
    Ok(Recovered {
        output: output.to_path_buf(),
        messages,
        last_t: order.last().map(|(t, _, _)| *t),
        damage: v.damage,
        unknown_messages,
    })
}
