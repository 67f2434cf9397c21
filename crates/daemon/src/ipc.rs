//! The iceoryx2 edge: one place that opens every shipcast service with the same settings,
//! whichever process (daemon, replay, simulator, test, client) comes first.
//!
//! Each stream is a publish-subscribe service carrying its payload from [`shipcast_msg`] plus an
//! event service of the same name that publishers notify after each send, so subscribers sleep
//! in a `WaitSet` until data arrives (no polling). Settings, identical for every process
//! (iceoryx2 refuses to open a service with other settings; they are the messages' own,
//! `shipcast_msg::service`): history 1 (a late joiner gets the
//! latest wave field, forecast, status), subscriber buffer [`SUBSCRIBER_BUFFER`],
//! [`MAX_PUBLISHERS`] publishers, [`MAX_SUBSCRIBERS`] subscribers, [`MAX_NODES`] nodes. Input
//! streams (`ship_state`, `wave_field`, `wave_record`, `wave_scan`) do not overflow (a full subscriber buffer drops the new
//! sample, never an old one; a full-speed replay paces itself on the daemon's status instead:
//! a blocking, `RetryUntilDelivered` publisher was seen to lose samples here); output streams
//! (`forecast`, `operability`, `status`) overwrite the oldest sample, so a slow client never holds the daemon
//! back. `docs/payloads.md` lists these for clients in other languages.

use std::fmt::Debug;

use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

/// The iceoryx2 service flavour: inter-process, shared memory.
pub type Svc = ipc::Service;

pub use shipcast_msg::service::{
    DEFAULT_PREFIX, Direction, HISTORY, MAX_NODES, MAX_PUBLISHERS, MAX_SUBSCRIBERS, Names,
    SUBSCRIBER_BUFFER,
};

/// An iceoryx2 operation failed.
#[derive(Debug, thiserror::Error)]
#[error("iceoryx2: {what}: {detail}")]
pub struct IpcError {
    pub what: String,
    pub detail: String,
}

fn fail(what: impl Into<String>) -> impl FnOnce(&dyn Debug) -> IpcError {
    let what = what.into();
    move |e| IpcError {
        what,
        detail: format!("{e:?}"),
    }
}

/// Creates this process's iceoryx2 node. `IOX2_LOG_LEVEL` is set to `Error` unless the
/// environment says otherwise (iceoryx2 warns about its missing config file otherwise).
pub fn node(name: &str) -> Result<Node<Svc>, IpcError> {
    if std::env::var_os("IOX2_LOG_LEVEL").is_none() {
        iceoryx2::prelude::set_log_level(LogLevel::Error);
    }
    let node_name: NodeName = name
        .try_into()
        .map_err(|e| fail(format!("node name {name:?}"))(&e))?;
    NodeBuilder::new()
        .name(&node_name)
        .create::<Svc>()
        .map_err(|e| fail(format!("creating node {name:?}"))(&e))
}

fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    name.try_into()
        .map_err(|e| fail(format!("service name {name:?}"))(&e))
}

/// One end of a stream: the publish-subscribe service and its event service.
pub struct Stream<T: Debug + ZeroCopySend + 'static> {
    pub name: String,
    pub pubsub: iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, T, ()>,
    pub event: iceoryx2::service::port_factory::event::PortFactory<Svc>,
}

/// Opens (or creates) stream `name` with the shared settings.
pub fn stream<T: Debug + ZeroCopySend + 'static>(
    node: &Node<Svc>,
    name: &str,
    direction: Direction,
) -> Result<Stream<T>, IpcError> {
    let sn = service_name(name)?;
    let pubsub = node
        .service_builder(&sn)
        .publish_subscribe::<T>()
        .history_size(HISTORY)
        .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .enable_safe_overflow(direction.safe_overflow())
        .open_or_create()
        .map_err(|e| fail(format!("opening service {name:?}"))(&e))?;
    let event = node
        .service_builder(&sn)
        .event()
        .max_notifiers(MAX_PUBLISHERS)
        .max_listeners(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(|e| fail(format!("opening event service {name:?}"))(&e))?;
    Ok(Stream {
        name: name.to_owned(),
        pubsub,
        event,
    })
}

/// The receiving end: a subscriber and a listener to wait on.
pub struct Receiver<T: Debug + ZeroCopySend + 'static> {
    pub name: String,
    pub subscriber: Subscriber<Svc, T, ()>,
    pub listener: Listener<Svc>,
}

/// The sending end: a publisher and a notifier to wake receivers.
pub struct Sender<T: Debug + ZeroCopySend + 'static> {
    pub name: String,
    pub publisher: Publisher<Svc, T, ()>,
    pub notifier: Notifier<Svc>,
}

impl<T: Debug + ZeroCopySend + 'static> Stream<T> {
    /// Subscribers connected now.
    pub fn subscribers(&self) -> usize {
        use iceoryx2::service::port_factory::PortFactory as _;
        self.pubsub.dynamic_config().number_of_subscribers()
    }

    /// Publishers connected now.
    pub fn publishers(&self) -> usize {
        use iceoryx2::service::port_factory::PortFactory as _;
        self.pubsub.dynamic_config().number_of_publishers()
    }

    /// A receiver of this stream.
    pub fn receiver(&self) -> Result<Receiver<T>, IpcError> {
        Ok(Receiver {
            name: self.name.clone(),
            subscriber: self
                .pubsub
                .subscriber_builder()
                .create()
                .map_err(|e| fail(format!("subscribing to {:?}", self.name))(&e))?,
            listener: self
                .event
                .listener_builder()
                .create()
                .map_err(|e| fail(format!("listening on {:?}", self.name))(&e))?,
        })
    }

    /// A sender on this stream. A subscriber whose buffer is full misses the sample (inputs)
    /// or loses its oldest (outputs); nothing blocks (a blocking, `RetryUntilDelivered`
    /// publisher was seen to lose samples with iceoryx2 0.10).
    pub fn sender(&self) -> Result<Sender<T>, IpcError> {
        Ok(Sender {
            name: self.name.clone(),
            publisher: self
                .pubsub
                .publisher_builder()
                .backpressure_strategy(BackpressureStrategy::DiscardData)
                .create()
                .map_err(|e| fail(format!("publishing on {:?}", self.name))(&e))?,
            notifier: self
                .event
                .notifier_builder()
                .create()
                .map_err(|e| fail(format!("notifying on {:?}", self.name))(&e))?,
        })
    }
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Sender<T> {
    /// Sends a copy of `value` and wakes the receivers.
    pub fn send(&self, value: &T) -> Result<(), IpcError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| fail(format!("loaning a sample on {:?}", self.name))(&e))?;
        let sample = sample.write_payload(*value);
        sample
            .send()
            .map_err(|e| fail(format!("sending on {:?}", self.name))(&e))?;
        self.notify()
    }

    /// Wakes the receivers.
    pub fn notify(&self) -> Result<(), IpcError> {
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|e| fail(format!("notifying on {:?}", self.name))(&e))
    }
}

impl<T: Debug + ZeroCopySend + Default + 'static> Sender<T> {
    /// Loans a default sample, lets `fill` write it in shared memory (no copy of large
    /// payloads on the stack) and, only if `fill` returns true, sends it and wakes the
    /// receivers. A sample `fill` declines (a failed tick, a forecast that fails its check) is
    /// returned to the pool unsent: receivers never see a half-written or default payload.
    /// Returns whether it was sent.
    pub fn send_with(&self, fill: impl FnOnce(&mut T) -> bool) -> Result<bool, IpcError> {
        let mut sample = self
            .publisher
            .loan()
            .map_err(|e| fail(format!("loaning a sample on {:?}", self.name))(&e))?;
        if !fill(sample.payload_mut()) {
            drop(sample);
            return Ok(false);
        }
        sample
            .send()
            .map_err(|e| fail(format!("sending on {:?}", self.name))(&e))?;
        self.notifier
            .notify()
            .map(|_| true)
            .map_err(|e| fail(format!("notifying on {:?}", self.name))(&e))
    }
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Receiver<T> {
    /// Consumes pending wake-ups and takes every waiting sample with its publisher's id.
    pub fn drain(&self, mut each: impl FnMut(&T, u128)) -> Result<usize, IpcError> {
        self.listener
            .try_wait(|_| {})
            .map_err(|e| fail(format!("listening on {:?}", self.name))(&e))?;
        let mut n = 0;
        while let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| fail(format!("receiving on {:?}", self.name))(&e))?
        {
            each(sample.payload(), sample.header().publisher_id().value());
            n += 1;
        }
        Ok(n)
    }
}

impl<T: Debug + ZeroCopySend + 'static> Stream<T> {
    /// Finds the nodes on this service whose process died without cleaning up (kill -9),
    /// removes their resources (so a restarted publisher gets their slots) and returns their
    /// names. Only this service's nodes: other services' (and other daemons') are left alone.
    pub fn cleanup_dead_nodes(&self) -> Vec<String> {
        use iceoryx2::service::port_factory::PortFactory as _;
        let mut dead = Vec::new();
        let _ = self.pubsub.nodes(|state| {
            if let NodeState::Dead(view) = state {
                let name = view
                    .details()
                    .as_ref()
                    .map_or_else(|| "unnamed".to_owned(), |d| d.name().to_string());
                if view.try_remove_stale_resources().is_ok() {
                    dead.push(name);
                }
            }
            CallbackProgression::Continue
        });
        dead
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shipcast_msg::Forecast;

    /// A declined sample (a failed tick) never reaches a subscriber; a filled one does.
    #[test]
    fn send_with_sends_only_what_fill_accepts() {
        let node = node("shipcast-ipc-unit").unwrap();
        let name = format!("shipcast-unit-{}/forecast", std::process::id());
        let stream = stream::<Forecast>(&node, &name, Direction::Output).unwrap();
        let rx = stream.receiver().unwrap();
        let tx = stream.sender().unwrap();
        let declined = tx
            .send_with(|f| {
                f.seq = 41;
                false
            })
            .unwrap();
        assert!(!declined);
        let mut got = Vec::new();
        rx.drain(|f, _| got.push(f.seq)).unwrap();
        assert!(got.is_empty(), "a declined sample was sent: {got:?}");
        assert!(
            tx.send_with(|f| {
                f.seq = 42;
                true
            })
            .unwrap()
        );
        rx.drain(|f, _| got.push(f.seq)).unwrap();
        assert_eq!(got, [42]);
    }

    /// A radar scan (the largest payload, 70 kB) crosses shared memory intact: what arrives
    /// validates and converts back to the message that was sent.
    #[test]
    fn a_scan_crosses_iceoryx2_shared_memory() {
        use shipcast_core::waves::radar::fixtures::small_sweep;
        use shipcast_core::waves::wire;
        use shipcast_msg::{WaveScan, WaveScanJson};
        let sweep = small_sweep();
        let m = wire::scan_messages(&sweep, 0, 0).unwrap().remove(0);
        let node = node("shipcast-ipc-scan-unit").unwrap();
        let name = format!("shipcast-unit-{}/wave_scan", std::process::id());
        let stream = stream::<WaveScan>(&node, &name, Direction::Output).unwrap();
        let rx = stream.receiver().unwrap();
        let tx = stream.sender().unwrap();
        assert!(tx.send_with(|p| p.fill_from(&m).is_ok()).unwrap());
        let mut got = Vec::new();
        rx.drain(|p, _| {
            assert!(p.validate().is_ok());
            got.push(WaveScanJson::from(p));
        })
        .unwrap();
        // f32 on the wire: the message was made from f32 values, so it comes back exactly.
        assert_eq!(got, [m]);
    }
}
