//! shipcast-ingest: the ship's own sensors in — NMEA 0183 sentences (IEC 61162-1, and over UDP
//! as IEC 61162-450), the Seapath `$PSXN` sentences and the Seapath binary 23 and Kongsberg
//! EM Attitude 3000 telegrams — checked, put on one time line, fused into one ship state per
//! tick (`/ship_state`, what `shipcast serve` reads); and the same formats written from a
//! voyage, the simulator's sensors (`shipcast replay --nmea`). docs/sensors.md is the user's
//! guide: each format's units, signs and axes with its source, the time and the fusion, the
//! configuration.
//!
//! Pure except [`run`] (the sockets and files): bytes in, states out, so the tests and the fuzz
//! target drive exactly what the process runs. No iceoryx2 here: the command line
//! (`shipcast ingest`) publishes what [`run`] hands it. The rooms, each importing only from
//! those above it (`tests/layers.rs`), in the order data flows:
//!
//! | tier | module | what |
//! | --- | --- | --- |
//! | 0 | [`geo`] | latitude and longitude to the local earth frame, heading to yaw |
//! | 0 | [`reading`] | what a reading holds, and the kinds of refusal |
//! | 1 | [`sentence`] | one NMEA sentence to a reading in shipcast's units and signs |
//! | 1 | [`binary`] | one Seapath 23 or EM 3000 telegram to a reading (and back) |
//! | 2 | [`frames`] | bytes to sentences and telegrams (datagrams, streams, the IEC 61162-450 header) |
//! | 2 | [`clock`] | the reading's data time (the sensor's own, or its arrival) |
//! | 3 | [`fusion`] | readings to one state per tick (interpolated, derived, stale) |
//! | 4 | [`settings`] | the configuration, checked by key |
//! | 5 | [`pipeline`] | all of the above in one, with the counts |
//! | 6 | [`run`] | the input's I/O and the log |
//! | 6 | [`emit`] | a voyage written as the sensors would send it |

pub mod binary;
pub mod clock;
pub mod emit;
pub mod frames;
pub mod fusion;
pub mod geo;
pub mod pipeline;
pub mod reading;
pub mod run;
pub mod sentence;
pub mod settings;

pub use pipeline::{Counts, Ingest, Outcome};
pub use settings::IngestSettings;
