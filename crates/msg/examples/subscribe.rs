//! A subscriber of the daemon's forecasts, written against `shipcast-msg` and `iceoryx2`
//! alone: what an autonomy stack in Rust needs to follow `shipcast serve`.
//!
//! ```sh
//! cargo run --release -- demo                                   # or `serve` with a replay
//! cargo run -p shipcast-msg --example subscribe                 # another terminal
//! cargo run -p shipcast-msg --example subscribe -- shipcast/ 10 # prefix, forecasts to print
//! ```
//!
//! Prints, per forecast: its data time, its quality bits by name, and the heave and roll
//! forecast now and 30 s ahead with their ±2σ. Stops after the given count (default: never).

use std::time::Duration;

use iceoryx2::prelude::*;
use shipcast_msg::service::{
    DEFAULT_PREFIX, Direction, HISTORY, MAX_NODES, MAX_PUBLISHERS, MAX_SUBSCRIBERS, Names,
    SUBSCRIBER_BUFFER,
};
use shipcast_msg::{Forecast, ForecastJson, quality};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let prefix = args.next().unwrap_or_else(|| DEFAULT_PREFIX.to_owned());
    let count: Option<usize> = args.next().map(|n| n.parse()).transpose()?;
    set_log_level_from_env_or(LogLevel::Error);

    let node = NodeBuilder::new().create::<ipc::Service>()?;
    let name: ServiceName = Names::new(&prefix).forecast().as_str().try_into()?;
    // The settings every shipcast process opens the service with (iceoryx2 refuses others).
    let service = node
        .service_builder(&name)
        .publish_subscribe::<Forecast>()
        .history_size(HISTORY)
        .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .enable_safe_overflow(Direction::Output.safe_overflow())
        .open_or_create()?;
    let subscriber = service.subscriber_builder().create()?;
    println!("waiting for forecasts on {name}");

    let mut seen = 0;
    while node.wait(Duration::from_millis(100)).is_ok() {
        while let Some(sample) = subscriber.receive()? {
            let f = sample.payload();
            // The payload's twin validates every field by name (a corrupt or foreign sample).
            if let Err(e) = ForecastJson::from(f).validate() {
                eprintln!("forecast rejected: {e}");
                continue;
            }
            print(f);
            seen += 1;
            if count.is_some_and(|n| seen >= n) {
                return Ok(());
            }
        }
    }
    Ok(())
}

/// One line per forecast: `t`, the quality, heave and roll now and at +30 s.
fn print(f: &Forecast) {
    let lead = (30.0 / f.dt).round() as usize;
    let at = |dof: usize, h: usize| {
        let h = h.min(f.horizon as usize - 1);
        format!("{:+.2} ± {:.2}", f.mean[dof][h], 2.0 * f.std[dof][h])
    };
    let flags = quality::names(f.quality);
    println!(
        "t {:7.1} s  {:<24}  heave {} m, +30 s {} m  roll {} rad, +30 s {} rad",
        f.t,
        if flags.is_empty() {
            "good".to_owned()
        } else {
            flags.join(",")
        },
        at(2, 0),
        at(2, lead),
        at(3, 0),
        at(3, lead),
    );
}
