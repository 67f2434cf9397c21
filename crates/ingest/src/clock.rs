//! Which time a reading is given: the sensor's own (resolved to a date) or its arrival.
//!
//! `[time] source = "sensor"` (the default): a telegram's or tag block's full UTC time is
//! taken as it is; a UTC time of day (GGA, RMC, ZDA, PASHR) is put on the date that brings it
//! nearest its own tag block's `c:` (when the datagram was sent), else the latest full time the
//! sensors gave (RMC's and ZDA's date, a telegram's clock, a tag block's `c:`), or, before any,
//! nearest the host's clock; a sentence with no time at all
//! and no tag block (HDT, PSXN without IEC 61162-450, the EM 3000 telegram) takes its arrival
//! time, and is counted (`arrival_stamped`): right only when the host's clock follows the
//! sensors' (NTP from the GNSS). `"arrival"`: every reading takes the host's clock at arrival.
//! Either way the data time is the UTC time less `[time] epoch_unix_s`, on a microsecond grid
//! (the formats' finest resolution is 0.1 ms; the grid removes the rounding of large UNIX
//! times, so a 10 Hz fix lands exactly on the daemon's 0.5 s tick).

use serde::{Deserialize, Serialize};

use shipcast_msg::MAX_T;

use crate::reading::{Kind, Measured, Reading, Rejected, Stamp};

/// The UTC times (s since 1970) a sensor's time may be: 2000-01-01 to 2200-01-01.
const PLAUSIBLE_UNIX: (f64, f64) = (946_684_800.0, 7_258_118_400.0);

/// Where reading times come from (`[time] source`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TimeSource {
    #[default]
    Sensor,
    Arrival,
}

/// The reading time resolver.
#[derive(Debug, Clone)]
pub struct Clock {
    source: TimeSource,
    epoch_unix: f64,
    /// The latest full UTC time the sensors gave.
    reference: Option<f64>,
}

const DAY: f64 = 86_400.0;

impl Clock {
    pub fn new(source: TimeSource, epoch_unix: f64) -> Self {
        Self {
            source,
            epoch_unix,
            reference: None,
        }
    }

    /// The data time (s) of `r`, arriving at host time `arrival_unix`, and whether it was
    /// stamped with its arrival for want of a time of its own; a time before 2000, after
    /// 2200 or before the epoch is refused.
    pub fn data_time(&mut self, r: &Reading, arrival_unix: f64) -> Result<(f64, bool), Rejected> {
        let (t, by_arrival) = self.resolve(r, arrival_unix);
        let unix = t + self.epoch_unix;
        if !(PLAUSIBLE_UNIX.0..=PLAUSIBLE_UNIX.1).contains(&unix) || !(0.0..=MAX_T).contains(&t) {
            return Err(Rejected::new(
                Kind::OutOfRange,
                format!(
                    "{}: time {unix} s since 1970 is not from 2000–2200 at or after the epoch ({} s)",
                    r.format, self.epoch_unix
                ),
            ));
        }
        Ok((t, by_arrival))
    }

    fn resolve(&mut self, r: &Reading, arrival_unix: f64) -> (f64, bool) {
        let (unix, by_arrival) = match (self.source, r.stamp) {
            (TimeSource::Arrival, _) => (arrival_unix, false),
            (TimeSource::Sensor, Stamp::Unix(u)) => {
                self.reference = Some(u);
                (u, false)
            }
            (TimeSource::Sensor, Stamp::TimeOfDay(s)) => {
                let date = r.values.iter().find_map(|m| match m {
                    Measured::Date { unix } => Some(*unix),
                    _ => None,
                });
                let near = r.sent_unix.or(self.reference).unwrap_or(arrival_unix);
                let unix = date.unwrap_or_else(|| nearest(s, near));
                self.reference = Some(unix);
                (unix, false)
            }
            (TimeSource::Sensor, Stamp::None) => (arrival_unix, true),
        };
        (((unix - self.epoch_unix) * 1e6).round() * 1e-6, by_arrival)
    }
}

/// The UTC time with time of day `s` nearest `reference`.
fn nearest(s: f64, reference: f64) -> f64 {
    let day = (reference / DAY).floor() * DAY;
    [day - DAY, day, day + DAY]
        .map(|d| d + s)
        .into_iter()
        .min_by(|a, b| (a - reference).abs().total_cmp(&(b - reference).abs()))
        .unwrap_or(day + s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(stamp: Stamp) -> Reading {
        Reading::new("GGA", stamp, vec![])
    }

    #[test]
    fn a_time_of_day_takes_the_nearest_date_across_midnight() {
        let mut c = Clock::new(TimeSource::Sensor, 0.0);
        let midnight = 20_000.0 * DAY;
        // Host clock just after midnight, the fix from just before it: yesterday.
        let (t, _) = c
            .data_time(&at(Stamp::TimeOfDay(DAY - 0.5)), midnight + 0.2)
            .unwrap();
        assert_eq!(t, midnight - 0.5);
        // A full time sets the reference; then 00:00:01 is the next day.
        c.data_time(&at(Stamp::Unix(midnight - 1.0)), 0.0).unwrap();
        assert_eq!(
            c.data_time(&at(Stamp::TimeOfDay(1.0)), 0.0).unwrap().0,
            midnight + 1.0
        );
        // No time at all: the arrival, counted.
        assert_eq!(
            c.data_time(&at(Stamp::None), midnight + 123.25).unwrap(),
            (midnight + 123.25, true)
        );
        // A time from 1970 or 2300 is refused.
        assert_eq!(
            c.data_time(&at(Stamp::Unix(5.0)), 0.0).unwrap_err().kind,
            Kind::OutOfRange
        );
        assert!(c.data_time(&at(Stamp::Unix(1e10)), 0.0).is_err());
    }

    #[test]
    fn a_first_time_of_day_takes_its_tag_block_date_not_the_host_clock() {
        // A recorded voyage from midnight, replayed a day later: the first GGA (00:00:00)
        // comes in a datagram whose `c:` says midnight; the host's clock says tomorrow.
        let midnight = 20_000.0 * DAY;
        let mut c = Clock::new(TimeSource::Sensor, midnight);
        let gga = Reading {
            sent_unix: Some(midnight + 0.004),
            ..at(Stamp::TimeOfDay(0.0))
        };
        assert_eq!(
            c.data_time(&gga, midnight + DAY - 600.0).unwrap(),
            (0.0, false)
        );
    }

    #[test]
    fn data_time_is_on_the_microsecond_grid_from_the_epoch() {
        let epoch = 1_798_000_000.0;
        let mut c = Clock::new(TimeSource::Sensor, epoch);
        for k in 0..1000 {
            let (t, _) = c
                .data_time(&at(Stamp::Unix(epoch + f64::from(k) * 0.1)), 0.0)
                .unwrap();
            assert_eq!(t, (f64::from(k) * 0.1 * 1e6).round() * 1e-6);
        }
        let mut a = Clock::new(TimeSource::Arrival, epoch);
        assert_eq!(
            a.data_time(&at(Stamp::Unix(5.0)), epoch + 50.5).unwrap(),
            (50.5, false)
        );
    }
}
